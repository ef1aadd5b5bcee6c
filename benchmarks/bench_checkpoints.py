#!/usr/bin/env python3
"""What checkpoints cost an in-process run (adrl/experiments/checkpoints.py), measured in one run:

for a box-pushing run (readable JAL-AD learners, box9) and a navigation run (compiled Sarsa-AD
kernel, G1): the run's time without checkpoints and with one at every chunk of episodes (the
runner's CHUNK), side by side and alternating; so the cost of one checkpoint (state pickled,
written, fsynced, renamed), its size, what the default checkpoint_period costs a run, and how
long a resume takes to load one (from a kill to the run going on again, less process start).

Usage: .venv/bin/python benchmarks/bench_checkpoints.py [--episodes N] [--repeats N]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from adrl.experiments.checkpoints import CheckpointStore
from adrl.experiments.config import ExperimentConfig
from adrl.experiments.jobs import jobs_of
from adrl.experiments.runner import CHUNK, run_job

CASES = {
    "box pushing (JAL-AD, readable learners)": dict(task="box-pushing", maps=("box9",), variants=("jal-ad@0.1",),
                                                     num_agents=2, engine="reference"),
    "navigation (Sarsa-AD, compiled kernel)": dict(task="navigation", maps=("g1",), variants=("sarsa-ad@0.5",),
                                                    engine="compiled"),
}


def timed(config: ExperimentConfig, folder: Path | None) -> tuple[float, CheckpointStore | None]:
    job = jobs_of(config)[0]
    store = CheckpointStore(folder, config.to_json()) if folder is not None else None
    started = time.perf_counter()
    run_job((config, job, store))
    return time.perf_counter() - started, store


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10000, help="episodes per run (default 10000)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    default_period = ExperimentConfig().checkpoint_period
    for name, fields in CASES.items():
        for every in [CHUNK["reference" if fields["engine"] == "reference" else "kernel"]]:
            config = ExperimentConfig(runs=1, episodes=args.episodes, workers=1, checkpoint_period=1e-6, **fields)
            plain_config = ExperimentConfig(runs=1, episodes=args.episodes, workers=1, checkpoint_period=0, **fields)
            timed(plain_config, None)  # compile / warm up
            plain, checked, loads, sizes = [], [], [], []
            for repeat in range(args.repeats):
                with tempfile.TemporaryDirectory() as tmp:
                    order = [False, True] if repeat % 2 == 0 else [True, False]
                    for with_checkpoints in order:
                        if with_checkpoints:
                            seconds, store = timed(config, Path(tmp))
                            checked.append(seconds)
                            # the last mid-run checkpoint is kept as .prev beside the final one
                            state = next(Path(tmp, "checkpoints").glob("*.ckpt.prev"))
                            sizes.append(state.stat().st_size)
                            started = time.perf_counter()
                            assert store is not None and store.read(state, jobs_of(config)[0]).payload
                            loads.append(time.perf_counter() - started)
                        else:
                            plain.append(timed(plain_config, None)[0])
            count = args.episodes // every  # every chunk but the last, and the final one
            cost = statistics.median(c - p for c, p in zip(checked, plain, strict=False)) / count
            print(f"{name}, {args.episodes} episodes: {statistics.median(plain):.2f} s without checkpoints, "
                  f"{statistics.median(checked):.2f} s with one every {every} episodes ({count}): "
                  f"{1000 * cost:.1f} ms and {statistics.median(sizes) / 1e6:.2f} MB each; at the default "
                  f"checkpoint_period of {default_period:g} s that is {100 * cost / default_period:.2f}% of run time; "
                  f"loading one to resume: {1000 * statistics.median(loads):.0f} ms", flush=True)


if __name__ == "__main__":
    sys.exit(main())
