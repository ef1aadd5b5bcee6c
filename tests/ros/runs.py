"""Run the same configuration in-process and as nodes, for comparison."""

from __future__ import annotations

import subprocess
import threading
import time
from collections.abc import Callable
from pathlib import Path

from adrl.names import EPISODES_FILE
from adrl.runtime.in_process import run_in_process
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.launcher import episodes_done
from adrl.runtime.report import metric_rows, read_episode_table


def in_process_rows(config: LaunchConfig, episodes: int | None = None) -> list[tuple]:
    """The same run as ``config`` in-process (its first ``episodes``): what the nodes must reproduce exactly."""
    return metric_rows(run_in_process(config, episodes))


def distributed_rows(out: Path) -> list[tuple]:
    return metric_rows(read_episode_table(out / EPISODES_FILE))


def kill_9_once_running(pattern: str, out: Path, episodes: int) -> tuple[threading.Thread, dict[str, int]]:
    """A thread that SIGKILLs the process matching ``pattern`` once the run has finished ``episodes`` episodes."""
    killed: dict[str, int] = {}

    def kill() -> None:
        wait_for(lambda: episodes_done(out) >= episodes, timeout=120, what=f"{episodes} finished episodes")
        pids = subprocess.run(["pgrep", "-f", pattern], capture_output=True, text=True).stdout.split()
        killed["at_ns"] = time.time_ns()
        subprocess.run(["kill", "-9", pids[0]])

    thread = threading.Thread(target=kill, daemon=True)
    thread.start()
    return thread, killed


def wait_for(condition: Callable[[], bool], timeout: float, what: str, period: float = 0.1) -> None:
    """Poll ``condition`` until it holds; fail naming ``what`` after ``timeout`` s (a bound, not a guess)."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(period)
