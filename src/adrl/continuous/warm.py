"""Compile the continuous kernels once per machine (scripts/bootstrap.py runs this after adrl/kernels/warm.py,
whenever a source here changed), so no worker and no test compiles them while it is timed."""

from __future__ import annotations

import numpy as np

from ..learners.config import LearnerConfig
from ..maps import resolve_map
from .plane import plane_of
from .run import ContinuousKernel
from .team_run import ContinuousTeam


def compile_all() -> None:
    """One short run, greedy rollout and checkpoint round trip of the robot and of the team: every compiled function
    is typed by them."""
    seeds = np.random.SeedSequence(0).spawn(2)
    for kernel in (ContinuousKernel(plane_of(resolve_map("g1")), LearnerConfig(), 50, seeds[0], 2, 1),
                   ContinuousTeam(plane_of(resolve_map("box9")), LearnerConfig(), 50, seeds, 2, 1)):
        kernel.advance(2)
        kernel.greedy_path()
        kernel.restore(kernel.state())


if __name__ == "__main__":
    compile_all()
