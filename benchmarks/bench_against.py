#!/usr/bin/env python3
"""The distributed run's speed on this tree and on another commit, side by side: repeats alternate between
the two, so the machine's drift (+-30% over minutes) falls on both alike.

Each repeat runs benchmarks/bench_distributed.py's distributed two-agent box-pushing run (no recording) once
on each tree, in a fresh process, the order alternating; the figure is the median of the per-repeat ratios
(this tree / the other). The other commit is checked out in a temporary git worktree and run with this
environment's Python and packages, its own sources first on the path and its own numba cache.

Usage: .venv/bin/python benchmarks/bench_against.py COMMIT [--repeats N] [--episodes N]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NODE_PACKAGES = ("adrl_env_node", "adrl_agent_node", "adrl_oracle_node", "adrl_recorder_node", "adrl_ros")
RUN = """
import sys
sys.path.insert(0, sys.argv[1])
import bench_distributed, rclpy
rclpy.init()
print(bench_distributed.distributed_steps_per_second(int(sys.argv[2]), record=False)[0])
"""

WARM = """
import importlib
for name in ("adrl.kernels.warm", "adrl.learners.warm"):  # where warm lives since and before issue #31
    try:
        module = importlib.import_module(name)
    except ImportError:
        continue
    module.compile_all()
    break
"""


def tree_environment(tree: Path, cache: Path | None) -> dict[str, str]:
    """This environment with ``tree``'s sources first (the core and the node packages) and its numba cache."""
    env = dict(os.environ)
    if tree != ROOT:
        paths = [tree / "src", *(tree / "src" / name for name in NODE_PACKAGES)]
        env["PYTHONPATH"] = os.pathsep.join([*map(str, paths), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    return env


def steps_per_second(tree: Path, env: dict[str, str], episodes: int) -> float:
    run = subprocess.run([sys.executable, "-c", RUN, str(tree / "benchmarks"), str(episodes)], env=env,
                         cwd=tree, capture_output=True, text=True, check=True, timeout=1800)
    return float(run.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("commit", help="the commit to compare with (for example the one before a change)")
    parser.add_argument("--repeats", type=int, default=5, help="alternating pairs of runs (default 5)")
    parser.add_argument("--episodes", type=int, default=400, help="episodes of each run (default 400)")
    args = parser.parse_args()
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        other = Path(tmp) / "tree"
        subprocess.run(["git", "worktree", "add", "--detach", str(other), args.commit], cwd=ROOT, check=True,
                       capture_output=True)
        try:
            trees = {head: (ROOT, tree_environment(ROOT, None)),
                     args.commit: (other, tree_environment(other, Path(tmp) / "numba-cache"))}
            print(f"warming {args.commit}'s kernels (its own cache)", flush=True)
            subprocess.run([sys.executable, "-c", WARM], env=trees[args.commit][1], cwd=other, check=True,
                           capture_output=True)
            ratios = []
            for repeat in range(args.repeats):
                order = list(trees) if repeat % 2 == 0 else list(reversed(trees))
                rates = {name: steps_per_second(*trees[name], args.episodes) for name in order}
                ratios.append(rates[head] / rates[args.commit])
                print(f"repeat {repeat + 1}/{args.repeats}: {head} {rates[head]:,.0f} joint steps/s, "
                      f"{args.commit} {rates[args.commit]:,.0f} ({ratios[-1]:.3f})", flush=True)
            print(f"{head} / {args.commit}: median ratio {statistics.median(ratios):.3f} "
                  f"(per repeat {min(ratios):.3f}-{max(ratios):.3f}, {args.repeats} repeats)")
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(other)], cwd=ROOT, check=False)


if __name__ == "__main__":
    main()
