#!/usr/bin/env python3
"""Where a distributed step's time goes: the null-agent lockstep and distributed box pushing, stamped
step by step (adrl/runtime/step_timeline.py), their parts side by side (medians, microseconds).

The two runs differ in what the nodes do, not in transport: the same message types, QoS and executor.
A part that is longer in the run than in the lockstep is the nodes' own work, or its effect on the
deliveries (the same 2 cores run every process).

Usage: .venv/bin/python benchmarks/bench_step_timeline.py [--rounds N] [--episodes N]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_distributed as bench
import rclpy

from adrl.runtime.step_timeline import PARTS, TIMELINE_VARIABLE, segments


def stamped(folder: Path, run) -> tuple[float, dict[str, float]]:  # type: ignore[no-untyped-def]
    os.environ[TIMELINE_VARIABLE] = str(folder)
    try:
        rate = run()
    finally:
        del os.environ[TIMELINE_VARIABLE]
    return rate, segments(folder)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=6000, help="lockstep steps (default 6000)")
    parser.add_argument("--episodes", type=int, default=400, help="episodes of the distributed run (default 400)")
    args = parser.parse_args()
    rclpy.init()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            null_rate, null = stamped(Path(tmp) / "lockstep", lambda: bench.lockstep_ceiling(args.rounds))
            run_rate, run = stamped(Path(tmp) / "run",
                                    lambda: bench.distributed_steps_per_second(args.episodes, record=False)[0])
    finally:
        rclpy.shutdown()
    print(f"{'part of a step (median, us)':<62}{'null agents':>12}{'box pushing':>13}")
    for name in PARTS:
        print(f"{name:<62}{null.get(name, float('nan')):>12.1f}{run.get(name, float('nan')):>13.1f}")
    print(f"{'steps per second':<62}{null_rate:>12,.0f}{run_rate:>13,.0f}")


if __name__ == "__main__":
    main()
