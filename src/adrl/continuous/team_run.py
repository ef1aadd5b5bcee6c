"""One compiled run of a pushing team on a continuous plane, in parts (the interface of run.ContinuousKernel, so the
experiment runner drives it the same way; team_kernel.py says the algorithm)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..kernels.base import pcg64_state
from ..learners.config import LearnerConfig
from ..worlds.environment import METRIC_FIELDS, array_metric_rows
from . import team_discovery as d, team_kernel as k
from .features import WEIGHT_BITS
from .plane import Plane, Point
from .run import learner_codes, plane_numbers, regions
from .team import PUSH_SLOTS, PUSHES

PUSH_LIBRARY = d.KEY_BASE
"""Most distinct pushes one run may hold (A0's five included)."""


class ContinuousTeam:
    """One run of JAL / JAL-AD by ``len(seeds)`` agents pushing a box on ``plane``."""

    def __init__(self, plane: Plane, learner: LearnerConfig, max_decisions: int, seeds: list[np.random.SeedSequence],
                 episodes: int = 0, greedy_every: int = 0) -> None:
        self.plane, self.learner, self.max_decisions = plane, learner, max_decisions
        n = len(seeds)
        self.occ = np.ascontiguousarray(plane.occupancy, dtype=np.bool_)
        ncx, ncy = regions(plane, learner)
        self.fp = plane_numbers(plane, learner)
        self.ip = np.array([0, *learner_codes(learner, max_decisions, ncx, ncy, greedy_every, episodes), n], np.int64)
        self.w = np.zeros((n, 1 << WEIGHT_BITS), np.float64)
        self.axes = np.zeros(PUSH_LIBRARY, np.int64)
        self.counts_of = np.zeros(PUSH_LIBRARY, np.int64)
        self.counters = np.zeros(4, np.int64)
        self.keys = d.new_push_keys()
        for axis, count in PUSHES:
            d.push_id(self.keys, self.axes, self.counts_of, self.counters, axis, count)
        cells = ncx * ncy
        self.rc = np.zeros((cells, n, PUSH_SLOTS), np.int64)
        self.rc[:, :, :len(PUSHES)] = np.arange(len(PUSHES))
        self.rc_n = np.full((cells, n), len(PUSHES), np.int64)
        self.counts = np.zeros((n, cells, n, PUSH_SLOTS), np.float64)
        self.counts[:, :, :, :len(PUSHES)] = 1.0
        self.rngs = np.stack([pcg64_state(np.random.Generator(np.random.PCG64(s))) for s in seeds])
        self.trail = np.empty((max_decisions + 1, 2), np.float64)
        self.episodes = 0

    @property
    def dropped(self) -> int:
        """Discoveries dropped because a push set or the push library was full."""
        return int(self.counters[d.DROPPED])

    def advance(self, episodes: int) -> list[tuple[Any, ...]]:
        """The next ``episodes`` episodes' metric rows (METRIC_FIELDS order)."""
        out = np.zeros((episodes, len(METRIC_FIELDS)), np.float64)
        k.run(self.occ, self.fp, self.ip, self.w, self.axes, self.counts_of, self.keys, self.rc, self.rc_n,
              self.counts, self.counters, self.rngs, self.episodes, episodes, out, self.trail)
        self.episodes += episodes
        return array_metric_rows(out)

    def greedy_path(self) -> list[Point]:
        """The box's greedy path from the start now (the same as after the last episode)."""
        _, _, n = k.rollout(self.occ, self.fp, self.ip, self.w, self.axes, self.counts_of, self.rc, self.rc_n,
                            self.counts, self.rngs, self.trail)
        return [(float(x), float(y)) for x, y in self.trail[:n]]

    STATE = ("w", "axes", "counts_of", "counters", "rc", "rc_n", "counts", "rngs")

    def state(self) -> dict[str, Any]:
        return {**{name: getattr(self, name).copy() for name in self.STATE}, "episodes": self.episodes}

    def restore(self, state: dict[str, Any]) -> None:
        for name in self.STATE:
            getattr(self, name)[...] = state[name]
        self.keys = d.new_push_keys()
        for i in range(int(self.counters[d.COMP_N])):
            self.keys[int(self.axes[i]) * 100000 + int(self.counts_of[i]) + 50000] = i
        self.episodes = int(state["episodes"])
