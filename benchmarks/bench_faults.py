#!/usr/bin/env python3
"""What surviving faults costs a distributed run (issue #15), measured in one run:

1. one checkpoint of each node kind (the environment's snapshot, a compiled and a readable agent
   learner) after N box9 episodes: time to pickle, write, fsync and rename, and its size;
2. whole distributed runs of box pushing side by side: checkpoint_every 0 (none), the default and 10;
   the difference is the cost of checkpointing per episode and in total;
3. the time from a SIGKILL of an agent to the run going on again (every node restarted from the last
   checkpoint, its first new episode finished) and to it being back where it was when killed;
4. how much of a recording a SIGKILL of the recording environment loses: the time from the kill back to
   the last message `adrl repair` keeps (a chunk is flushed every 0.5 s; tests/ros/test_recording.py
   checks what survives is exactly the run's start, this prints how much of it).

Usage: .venv/bin/python benchmarks/bench_faults.py [--episodes N]
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from adrl.checkpoint_files import write_checkpoint
from adrl.learners.config import LearnerConfig
from adrl.learners.registry import build_team_run
from adrl.protocol.episode import run_episode
from adrl.runtime.launcher import episodes_done
from adrl.runtime.run_checkpoints import CHECKPOINT_EVERY

LEARNER = LearnerConfig(alpha=0.25, gamma=0.9, epsilon=0.01, delta=0.1)
KEY = bytes(32)
"""The MAC key of the timed writes (any 32 bytes: the MAC costs the same)."""
RUN = """
world: {{task: box-pushing, map: box9}}
episodes: {episodes}
checkpoint_every: {every}
record: true
learner: {{alpha: 0.25, gamma: 0.9, epsilon: 0.01, delta: 0.1}}
agents: [{{id: x, learner: jal-ad@0.1}}, {{id: y, learner: jal-ad@0.1}}]
"""


def node_checkpoints(episodes: int) -> None:
    from adrl_env_node.checkpointing import EnvSnapshot

    from adrl.kernels.warm import compile_agent

    compile_agent()  # as every agent node does before it registers
    for engine in ("compiled", "reference"):
        env, agents = build_team_run("box-pushing", "box9", 1000, [("jal-ad@0.1", LEARNER)] * 2, 0, 0, engine)
        for _ in range(episodes):
            run_episode(env, agents)
        with tempfile.TemporaryDirectory() as tmp:
            counts = {"/adrl/state": 10**6}
            snapshot = EnvSnapshot(env, env.reset(), episodes, counts, counts, counts)
            items = {"environment": snapshot, f"agent ({type(agents[0]).__name__})": agents[0]}
            for name, payload in items.items():
                if engine == "reference" and name == "environment":
                    continue
                times = []
                for _ in range(5):
                    started = time.perf_counter()
                    size = write_checkpoint(Path(tmp, "x.ckpt"), {"config": "bench"}, payload, KEY,
                                            {"cost": env.oracle})
                    times.append(time.perf_counter() - started)
                print(f"one checkpoint after {episodes} episodes, {name}: {1000 * statistics.median(times):.1f} ms "
                      f"(median of 5), {size / 1e3:.0f} kB", flush=True)


def launched(episodes: int, every: int, folder: Path, kill_at: int | None = None) -> dict[str, float]:
    folder.mkdir(parents=True, exist_ok=True)
    launch_file = folder / f"run{every}.yaml"
    launch_file.write_text(RUN.format(episodes=episodes, every=every))
    out = folder / f"out{every}-{kill_at}"
    started = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "adrl.cli", "launch", str(launch_file), "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    figures: dict[str, float] = {}
    if kill_at is not None:
        while episodes_done(out) < kill_at:
            time.sleep(0.01)
        pids = subprocess.run(["pgrep", "-f", f"agent_node .*adrl_agent_y.*{out}"], capture_output=True, text=True)
        killed_at, done = time.monotonic(), episodes_done(out)
        os.kill(int(pids.stdout.split()[0]), signal.SIGKILL)
        boundary = done // every * every
        while episodes_done(out) > boundary:  # the environment rewrote episodes.csv to the boundary
            time.sleep(0.01)
        while episodes_done(out) <= boundary:
            time.sleep(0.01)
        figures["going on"] = time.monotonic() - killed_at
        while episodes_done(out) < done:
            time.sleep(0.01)
        figures["back"] = time.monotonic() - killed_at
        figures["rerun"] = done - boundary
    _, err = proc.communicate(timeout=900)
    if proc.returncode != 0:
        raise SystemExit(f"the run with checkpoint_every {every} failed: {err}")
    figures["wall"] = time.monotonic() - started
    return figures


def recording_lost_at_kill(folder: Path, episodes: int = 30) -> float:
    """Seconds of a recorded run lost when its environment is killed with SIGKILL after ``episodes``."""
    from adrl.logs.reader import read_info, repair

    folder.mkdir(parents=True, exist_ok=True)
    launch_file = folder / "killed.yaml"
    launch_file.write_text(RUN.format(episodes=100000, every=0) + "restart: never\n")
    out = folder / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "adrl.cli", "launch", str(launch_file), "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    while episodes_done(out) < episodes:
        time.sleep(0.01)
    pids = subprocess.run(["pgrep", "-f", f"env_node.*{out}"], capture_output=True, text=True).stdout.split()
    killed_ns = time.time_ns()
    os.kill(int(pids[0]), signal.SIGKILL)
    proc.wait(timeout=300)
    return (killed_ns - read_info(repair(out / "run.mcap").output).end_ns) / 1e9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=2000, help="episodes of each distributed run (default 2000)")
    parser.add_argument("--repeats", type=int, default=3, help="runs of each setting, in rotating order (default 3)")
    args = parser.parse_args()
    node_checkpoints(1000)
    settings = (0, CHECKPOINT_EVERY, 10)
    with tempfile.TemporaryDirectory() as tmp:
        walls: dict[int, list[float]] = {every: [] for every in settings}
        for repeat in range(args.repeats):
            for every in settings[repeat % 3:] + settings[:repeat % 3]:
                walls[every].append(launched(args.episodes, every, Path(tmp) / f"r{repeat}")["wall"])
        plain = statistics.median(walls[0])
        for every in settings[1:]:
            wall, count = statistics.median(walls[every]), (args.episodes - 1) // every
            print(f"distributed box pushing, {args.episodes} episodes, checkpoint_every {every}: {wall:.1f} s against "
                  f"{plain:.1f} s without (medians of {args.repeats}, rotating order: {100 * (wall - plain) / plain:+.1f}%;"
                  f" {count} checkpoints, {1000 * (wall - plain) / count:+.0f} ms each); per run "
                  f"{', '.join(f'{w:.1f}' for w in walls[every])} vs {', '.join(f'{w:.1f}' for w in walls[0])} s",
                  flush=True)
        fault = launched(args.episodes, CHECKPOINT_EVERY, Path(tmp), kill_at=args.episodes // 2 + CHECKPOINT_EVERY // 2)
        print(f"SIGKILL of an agent at episode {args.episodes // 2 + CHECKPOINT_EVERY // 2}: the run goes on (first new "
              f"episode after the checkpoint) {fault['going on']:.1f} s after the kill, is back where it was "
              f"{fault['back']:.1f} s after it ({fault['rerun']:.0f} episodes run again); whole run {fault['wall']:.1f} s",
              flush=True)
        lost = [recording_lost_at_kill(Path(tmp) / f"kill{repeat}") for repeat in range(args.repeats)]
        print(f"SIGKILL of the recording environment after 30 episodes: {statistics.median(lost):.2f} s of the run lost "
              f"(median of {args.repeats}: {', '.join(f'{s:.2f}' for s in lost)} s; flush period 0.5 s)", flush=True)


if __name__ == "__main__":
    sys.exit(main())
