#!/usr/bin/env python3
"""Map loading: wall time and peak memory of `adrl map`'s load and validation, per map size.

Usage: .venv/bin/python benchmarks/bench_maps.py [--sizes 500 1000 2000 3000]

Each size runs in a fresh process (peak RSS is per process): a text map of N x N tiles with
a wall that leaves one gap, so the reachability search crosses most of the map. The figures
chose ADRL_MAX_MAP_TILES' default (adrl/maps/validate.py).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

PROBE = """
import resource, sys, time
from adrl.maps import load_map
started = time.perf_counter()
m = load_map(sys.argv[1])
print(f"{time.perf_counter() - started:.2f} {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f}")
"""


def write_map(path: Path, n: int) -> None:
    wall = n // 2
    with open(path, "w") as out:
        out.write(f"start: 0 0\ngoal: {n} {n}\ngrid:\n")
        for row in range(n):  # the first row written is the top; the gap is in the top row
            out.write("." * n + "\n" if row == 0 else "." * wall + "##" + "." * (n - wall - 2) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[500, 1000, 2000, 3000])
    args = parser.parse_args()
    env = dict(os.environ, ADRL_MAX_MAP_TILES=str(max(args.sizes) ** 2))
    subprocess.run([sys.executable, "-c", "from adrl.maps import validate"], check=True)  # numba cache warm
    print(f"{'map':>12} {'tiles':>11} {'load+validate s':>16} {'peak RSS MB':>12}")
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.sizes:
            path = Path(tmp) / f"m{n}.map"
            write_map(path, n)
            out = subprocess.run([sys.executable, "-c", PROBE, str(path)], env=env, capture_output=True,
                                 text=True, check=True).stdout.split()
            print(f"{n:>5} x {n:<5} {n * n:>11,} {out[0]:>16} {out[1]:>12}")


if __name__ == "__main__":
    main()
