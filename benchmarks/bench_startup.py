#!/usr/bin/env python3
"""Start-up: `adrl --help` and a small run from the command line, wall time, on this tree and (with
--against COMMIT) another commit side by side, repeats alternating; then where this tree's small run spends it.

The small run is issue #36's: `adrl run --preset box-pushing --runs 2 --episodes 300` (two variants, two runs,
300 episodes, default workers), with its figures and with --no-figures, and with --workers 1. Targets: the
small run within 1.5 s, `adrl --help` within 0.3 s. The other commit runs in a git worktree under build/against/
with this environment's Python and its own numba cache (both kept, so a second run need not compile), warmed by
one untimed small run.

Usage: .venv/bin/python benchmarks/bench_startup.py [--against COMMIT] [--repeats N] [--warm-only]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_against import ROOT, tree_environment

SMALL = ["run", "--preset", "box-pushing", "--runs", "2", "--episodes", "300"]
CASES = {"adrl --help": ["--help"], "small run": SMALL, "small run --no-figures": [*SMALL, "--no-figures"],
         "small run --workers 1": [*SMALL, "--workers", "1"]}

PHASES = """
import time
started = time.perf_counter()
import adrl.cli
from adrl.experiments import runner
from adrl.experiments.config import paper_box_pushing
from adrl.experiments.jobs import Job
imported = time.perf_counter()
config = paper_box_pushing(runs=2, episodes=300)
kernel = runner.compiled_kernel(config, Job("box9", config.variants[0], 0))
loaded = time.perf_counter()
kernel.advance(300)
ran = time.perf_counter()
import multiprocessing
with multiprocessing.get_context("spawn").Pool(1) as pool:
    pool.apply(runner.run_job, ((config, Job("box9", config.variants[0], 1), None),))
    pooled = time.perf_counter()
import tempfile
from pathlib import Path
from adrl.experiments import figures
figures_imported = time.perf_counter()
import dataclasses
results = runner.run_jobs(dataclasses.replace(config, workers=1))
with tempfile.TemporaryDirectory() as tmp:
    drawn_from = time.perf_counter()
    figures.write_figures(config, results, Path(tmp))
    drawn = time.perf_counter()
print(imported - started, loaded - imported, ran - loaded, pooled - ran, figures_imported - pooled, drawn - drawn_from)
"""


def wall(tree: Path, env: dict[str, str], argv: list[str], out: Path) -> float:
    """One CLI call's wall time, in a fresh process (a run writes into ``out``)."""
    extra = ["--out", str(out)] if argv[:1] == ["run"] else []
    started = time.perf_counter()
    subprocess.run([sys.executable, "-m", "adrl.cli", *argv, *extra], env=env, cwd=tree, check=True,
                   capture_output=True, timeout=600)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", metavar="COMMIT", help="also time this commit, alternating with this tree")
    parser.add_argument("--repeats", type=int, default=7, help="alternating repeats of each case (default 7)")
    parser.add_argument("--warm-only", action="store_true", help="only compile or load each tree's kernels")
    args = parser.parse_args()
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout.strip()
    trees = {head: (ROOT, tree_environment(ROOT, None))}
    if args.against:
        other = ROOT / "build" / "against" / args.against
        if not other.exists():
            subprocess.run(["git", "worktree", "add", "--detach", str(other), args.against], cwd=ROOT, check=True,
                           capture_output=True)
        trees[args.against] = (other, tree_environment(other, other.with_name(f"{args.against}-numba")))
        print(f"{args.against}: the worktree {other} and its numba cache beside it are kept for the next run "
              f"(git worktree remove {other} when done)", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name, (tree, env) in trees.items():
            print(f"warming {name} (one untimed small run: its kernels compiled or loaded)", flush=True)
            wall(tree, env, [*SMALL, "--no-figures"], Path(tmp) / "warm")
        if args.warm_only:
            return
        times: dict[tuple[str, str], list[float]] = {(c, n): [] for c in CASES for n in trees}
        for repeat in range(args.repeats):
            for case, argv in CASES.items():
                order = list(trees) if repeat % 2 == 0 else list(reversed(trees))
                for name in order:
                    times[case, name].append(wall(*trees[name], argv, Path(tmp) / f"run-{repeat}"))
            print(f"repeat {repeat + 1}/{args.repeats} done", flush=True)
        targets = {"adrl --help": 0.3, "small run": 1.5}
        for case in CASES:
            cells = "; ".join(f"{name} {statistics.median(times[case, name]):.2f} s "
                              f"({min(times[case, name]):.2f}-{max(times[case, name]):.2f})" for name in trees)
            target = f" (target <= {targets[case]} s)" if case in targets else ""
            print(f"{case:<24} median of {args.repeats}: {cells}{target}")
    phases = subprocess.run([sys.executable, "-c", PHASES], cwd=ROOT, capture_output=True, text=True, check=True)
    imported, loaded, ran, pooled, plotting, drawn = map(float, phases.stdout.split())
    print(f"{head} in-process phases of the small run: imports {imported:.2f} s; the first kernel loaded from the "
          f"cache {loaded:.2f} s; one run of 300 episodes {ran:.3f} s; one run in a freshly spawned pool process "
          f"{pooled:.2f} s; importing the figures' module (matplotlib) {plotting:.2f} s; drawing them {drawn:.2f} s")


if __name__ == "__main__":
    main()
