"""Run the same configuration in-process and as nodes, for comparison."""

from __future__ import annotations

from pathlib import Path

from adrl.runtime.in_process import run_in_process
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.report import metric_rows, read_episodes


def in_process_rows(config: LaunchConfig) -> list[tuple]:
    """The same run as ``config`` in-process: what the nodes must reproduce exactly."""
    return metric_rows(run_in_process(config))


def distributed_rows(out: Path) -> list[tuple]:
    return metric_rows(read_episodes(out / "episodes.csv"))
