"""Re-run a recorded configuration and seed, and compare its episodes with the log."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import LogError
from ..runtime.in_process import run_in_process
from ..runtime.launch_config import LaunchConfig, check_trusted
from ..runtime.report import metric_rows
from .reader import read_episodes, read_info


@dataclass
class RerunReport:
    episodes: int
    mismatch: int | None
    """First episode whose metrics differ, or None when all match."""
    detail: str = ""

    @property
    def matches(self) -> bool:
        return self.mismatch is None


def rerun(path: str | Path, trust_plugins: bool = False) -> RerunReport:
    """Re-run the log's recorded launch configuration in-process; a record that names plugin learners is only
    read with ``trust_plugins`` (``check_trusted``)."""
    info = read_info(path)
    if "launch" not in info.run:
        raise LogError(f"{path}: the run record has no launch configuration; cannot re-run it")
    check_trusted(info.run["launch"], str(path), trust_plugins)
    config = LaunchConfig.from_dict(info.run["launch"], f"{path} (run record)")
    recorded = metric_rows(read_episodes(path))
    if not recorded:
        raise LogError(f"{path}: the log holds no episode summary to compare with")
    fresh = metric_rows(run_in_process(config, episodes=len(recorded)))
    for i, (a, b) in enumerate(zip(recorded, fresh, strict=False)):
        if a != b:
            return RerunReport(len(recorded), i, f"episode {i}: recorded {a}, re-run {b}")
    return RerunReport(len(recorded), None)
