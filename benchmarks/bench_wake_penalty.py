#!/usr/bin/env python3
"""What waking costs: one step's StepState encoding (a few microseconds of Python) timed back to back,
after a sleep as long as a lockstep step's wait, after the caches were flushed, and after the same sleep
with the CPU wake-up latency request held (adrl/runtime/low_latency.py), side by side.

A node of a distributed run does its work right after waking from such a wait; the difference between
the first two rows is what idle states cost each piece of work (docs/design.md, "Distributed speed").

Usage: .venv/bin/python benchmarks/bench_wake_penalty.py [--calls N] [--sleep-us N]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

from adrl.messages import Wire
from adrl.runtime.low_latency import cpu_latency_request
from adrl.worlds.environment import StateObservation


def timed(work: Callable[[], object], before: Callable[[], object], calls: int) -> tuple[float, float]:
    """Median and mean microseconds of ``work``, each call after ``before``."""
    times = []
    for _ in range(calls):
        before()
        started = time.perf_counter_ns()
        work()
        times.append((time.perf_counter_ns() - started) / 1000)
    return statistics.median(times), statistics.mean(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=3000, help="timed calls per row (default 3000)")
    parser.add_argument("--sleep-us", type=int, default=600, help="the wait before each call (default 600 us)")
    args = parser.parse_args()
    wire, ids = Wire(), ("x", "y")
    observation = StateObservation(3, 10, (4, 5), 0.0, False, False, ())

    def encode() -> bytes:
        wire.begin_step()
        return wire.state(observation, ((1, 0), (0, 1)), ids)

    pause = args.sleep_us / 1e6
    flushed = np.zeros(32 * 1024 * 1024 // 8)
    rows = [("back to back", lambda: None, False, args.calls),
            (f"after a {args.sleep_us} us sleep", lambda: time.sleep(pause), False, args.calls),
            ("after flushing 32 MB of cache", lambda: flushed.__iadd__(1.0), False, max(1, args.calls // 6)),
            (f"after a {args.sleep_us} us sleep, request held", lambda: time.sleep(pause), True, args.calls)]
    print(f"{'StepState encoding, microseconds':<44}{'median':>9}{'mean':>9}")
    for name, before, held, calls in rows:
        with cpu_latency_request(held) as said:
            if said is not None and "held" not in said:
                print(f"{name:<44}  not measured: {said}")
                continue
            median, mean = timed(encode, before, calls)
        print(f"{name:<44}{median:>9.1f}{mean:>9.1f}")


if __name__ == "__main__":
    main()
