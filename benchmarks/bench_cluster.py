#!/usr/bin/env python3
"""What Ray costs and gives (issue #34), measured in one run on this machine (needs root for part 3):

1. the navigation reproduction's runs (2 maps x 4 variants x 20 runs x 10,000 episodes; `adrl run --preset
   navigation --no-figures`) on the process pool, on a Ray the command starts (`--cluster ray`) and on a Ray
   already running (`ray start --head`, 2 CPUs; `--cluster 127.0.0.1:6379`: a cluster's case), the whole
   command's wall time, repeats alternating;
2. the per-task overhead: the slope of wall time against the number of one-episode runs (40 and 400), on
   each engine (the slope leaves out each engine's start);
3. a two-node Ray cluster in two simulated hosts (a network namespace each, one CPU per node) against its
   head alone: the speed-up of the runs (the time Ray reports from the first task's submission to the last
   result) and of the whole command, on the same reproduction.

Usage: .venv/bin/python benchmarks/bench_cluster.py [--repeats N] [--skip-hosts]
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.cluster.ray_hosts import new_ray_root, ray_cluster, ray_env, run_on, wait_until_gone  # noqa: E402
from tests.ros.hosts import SimulatedHosts  # noqa: E402

BIN = Path(sys.executable).parent
ADRL = str(BIN / "adrl")
REPRODUCTION = ["--preset", "navigation", "--no-figures", "--checkpoint-period", "0", "--workers", "2"]


def timed(command: list[str], env: dict[str, str] | None = None) -> float:
    started = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True, env=env)
    return time.perf_counter() - started


def engines(folder: Path, flags: list[str], ray_root: Path, label: str) -> dict[str, float]:
    """One timing of ``adrl run FLAGS`` per engine, pool first."""
    pool = timed([ADRL, "run", *flags, "--out", str(folder / f"{label}-pool")])
    ray = timed([ADRL, "run", *flags, "--cluster", "ray", "--out", str(folder / f"{label}-ray")], ray_env(ray_root))
    return {"pool": pool, "ray": ray}


def part_engines(folder: Path, repeats: int, ray_root: Path) -> None:
    print("1. navigation reproduction's runs (160 runs x 10,000 episodes), wall time of the whole command")
    times: dict[str, list[float]] = {"pool": [], "ray": [], "running": []}
    head = subprocess.Popen([str(BIN / "ray"), "start", "--head", "--block", "--num-cpus=2", "--port=6379",
                             "--node-ip-address=127.0.0.1", "--include-dashboard=false", "--disable-usage-stats"],
                            env=ray_env(ray_root), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for i in range(repeats):
            for engine, seconds in engines(folder, REPRODUCTION, ray_root, f"r{i}").items():
                times[engine].append(seconds)
            times["running"].append(timed([ADRL, "run", *REPRODUCTION, "--cluster", "127.0.0.1:6379", "--out",
                                           str(folder / f"r{i}-running")], ray_env(ray_root)))
            print(f"   repeat {i + 1}: pool {times['pool'][-1]:.1f} s, Ray started by the command "
                  f"{times['ray'][-1]:.1f} s, Ray already running {times['running'][-1]:.1f} s", flush=True)
    finally:
        head.terminate()
        head.wait(timeout=60)
    pool = statistics.median(times["pool"])
    for engine, label in (("ray", "Ray started by the command"), ("running", "Ray already running")):
        ray = statistics.median(times[engine])
        print(f"   median: pool {pool:.1f} s, {label} {ray:.1f} s: {100 * (ray / pool - 1):+.1f}% (target <= +5%)")


def part_overhead(folder: Path, repeats: int, ray_root: Path) -> None:
    print("2. per-task overhead: wall time of N one-episode runs, slope between N = 40 and N = 400")
    tiny = ["--maps", "g1", "--variants", "sarsa", "--episodes", "1", "--greedy-every", "0", "--no-figures",
            "--checkpoint-period", "0", "--workers", "2"]
    slopes: dict[str, list[float]] = {"pool": [], "ray": []}
    for i in range(repeats):
        small = engines(folder, [*tiny, "--runs", "40"], ray_root, f"t40-{i}")
        large = engines(folder, [*tiny, "--runs", "400"], ray_root, f"t400-{i}")
        for engine in slopes:
            slopes[engine].append((large[engine] - small[engine]) / 360)
    for engine, values in slopes.items():
        print(f"   {engine}: {1e3 * statistics.median(values):.2f} ms per task (median of {repeats}; 2 workers)")


def part_hosts(folder: Path, repeats: int) -> None:
    print("3. two simulated hosts (one CPU each) against the head alone: the reproduction's 160 runs")
    runs: dict[int, list[float]] = {1: [], 2: []}
    whole: dict[int, list[float]] = {1: [], 2: []}
    with SimulatedHosts(["head", "worker"]) as hosts:
        for i in range(repeats):
            for nodes in (["head"], ["head", "worker"]):
                root = new_ray_root()
                with ray_cluster(hosts, nodes, root, folder) as address:
                    started = time.perf_counter()
                    done = run_on(hosts, "head", [ADRL, "run", *REPRODUCTION, "--cluster", address, "--out",
                                                  str(folder / f"h{len(nodes)}-{i}")], root)
                    whole[len(nodes)].append(time.perf_counter() - started)
                    if done.returncode:
                        raise SystemExit(done.stderr)
                    runs[len(nodes)].append(float(re.search(r"Ray ran \d+ tasks in ([0-9.]+) s", done.stderr)[1]))
                wait_until_gone(root, 60)
            print(f"   repeat {i + 1}: runs {runs[1][-1]:.1f} s on one node, {runs[2][-1]:.1f} s on two; whole command "
                  f"{whole[1][-1]:.1f} s and {whole[2][-1]:.1f} s", flush=True)
    for label, table in (("runs", runs), ("whole command", whole)):
        one, two = statistics.median(table[1]), statistics.median(table[2])
        print(f"   median, {label}: one node {one:.1f} s, two nodes {two:.1f} s: speed-up {one / two:.2f}x")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--skip-hosts", action="store_true", help="leave out part 3 (it needs root)")
    args = parser.parse_args()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT)
    print(f"bench_cluster: {time.strftime('%Y-%m-%d')}, commit {commit.stdout.strip()}, {args.repeats} repeats")
    subprocess.run([ADRL, "run", *REPRODUCTION, "--runs", "1", "--episodes", "10", "--out", tempfile.mkdtemp()],
                   check=True, capture_output=True)  # the kernels compiled and cached before any timing
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        ray_root = new_ray_root()
        part_engines(folder, args.repeats, ray_root)
        part_overhead(folder, args.repeats, ray_root)
        if not args.skip_hosts:
            part_hosts(folder, args.repeats)
    return 0


if __name__ == "__main__":
    sys.exit(main())
