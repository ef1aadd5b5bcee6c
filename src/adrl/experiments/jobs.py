"""The unit of an experiment: one run of one variant on one map (a job), and what it gives back.

Apart from the runner so that what reads results (the summary, the claims, the figures) imports
these records and not the code that makes them.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .config import ExperimentConfig

__all__ = ["Job", "JobResult", "jobs_of"]


class Job(NamedTuple):
    map_spec: str
    variant: str
    run: int


@dataclass(frozen=True)
class JobResult:
    job: Job
    rows: list[tuple[float | int | bool, ...]]
    """One tuple of METRIC_FIELDS per episode."""
    greedy_path: Sequence[tuple[float, float]]
    """Run 0's greedy path after its last episode: tile corners, or a continuous task's points (empty for the
    other runs)."""
    resumed_from: int = 0
    """The episodes a checkpoint gave this run (0: it started from the first episode)."""

    @functools.cached_property
    def table(self) -> np.ndarray:
        """``rows`` as an episodes x METRIC_FIELDS float array, made once (the summary, the claims and the
        figures read each column many times)."""
        return np.array(self.rows, dtype=float).reshape(len(self.rows), -1)


def jobs_of(config: ExperimentConfig) -> list[Job]:
    return [Job(m, v, r) for m in config.maps for v in config.variants for r in range(config.runs)]
