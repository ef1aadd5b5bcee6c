"""One compiled run on a continuous plane that goes on in parts, as the tile kernels do: ``advance`` gives the
episodes' metric rows, ``state`` / ``restore`` make a checkpoint, ``greedy_path`` the learned path now
(the experiment runner drives it like NavigationKernel; adrl/experiments/runner.py)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..learners.config import APPROXIMATORS, LearnerConfig
from ..rng import BLOCK
from ..worlds.environment import METRIC_FIELDS, array_metric_rows
from . import kernel as k
from .features import ANGLE_SECTORS, WEIGHT_BITS
from .plane import Plane, Point

MODES = {"none": 0, "all": 1, "potential": 2}
LIBRARY = 8192
"""Most distinct displacements one run may hold (headings included)."""
SET_CAPACITY = 128
"""Most discovered actions one region (or, with action_scope 'everywhere', the one set) may hold; a discovery
beyond it is dropped and counted (``dropped``)."""


def regions(plane: Plane, learner: LearnerConfig) -> tuple[int, int]:
    """The regions' grid (columns, rows): squares one step length wide, or one region with action_scope
    'everywhere'."""
    if learner.action_scope == "everywhere":
        return 1, 1
    return max(1, math.ceil(plane.width / plane.step_length)), max(1, math.ceil(plane.height / plane.step_length))


def plane_numbers(plane: Plane, learner: LearnerConfig) -> np.ndarray:
    """The plane's and the learner's numbers in the compiled runs' order (kernel.py: TILE .. REGION)."""
    p = plane
    return np.array([p.tile, p.origin[0], p.origin[1], p.robot_radius, p.goal[0], p.goal[1], p.goal_radius, p.start[0],
                     p.start[1], p.step_length, learner.alpha, learner.gamma, learner.epsilon, learner.delta,
                     learner.tile_width * p.step_length, p.step_length], np.float64)


def learner_codes(learner: LearnerConfig, max_decisions: int, ncx: int, ncy: int, greedy_every: int,
                  episodes: int) -> list[int]:
    """The learner's and the run's codes in the compiled runs' order after K (kernel.py: MODE .. TOTAL)."""
    return [MODES[learner.discovery], APPROXIMATORS.index(learner.approximator), learner.tilings, ANGLE_SECTORS,
            max_decisions, int(learner.test_final_window), ncx, ncy, (1 << WEIGHT_BITS) - 1, greedy_every, episodes]


class ContinuousKernel:
    """One run of linear Sarsa / Sarsa-AD on ``plane`` (adrl/continuous/kernel.py says the algorithm)."""

    def __init__(self, plane: Plane, learner: LearnerConfig, max_decisions: int, seed: np.random.SeedSequence,
                 episodes: int = 0, greedy_every: int = 0) -> None:
        self.plane, self.learner, self.max_decisions = plane, learner, max_decisions
        self.occ = np.ascontiguousarray(plane.occupancy, dtype=np.bool_)
        ncx, ncy = regions(plane, learner)
        self.fp = plane_numbers(plane, learner)
        self.ip = np.array([plane.headings, *learner_codes(learner, max_decisions, ncx, ncy, greedy_every, episodes)],
                           np.int64)
        self.w = np.zeros(1 << WEIGHT_BITS, np.float64)
        self.lib = np.zeros((LIBRARY, 2), np.float64)
        self.lib_keys = np.zeros((LIBRARY, learner.tilings), np.int64)
        self.sets = np.zeros((ncx * ncy, SET_CAPACITY), np.int64)
        self.set_n = np.zeros(ncx * ncy, np.int64)
        self.counters = np.zeros(4, np.int64)
        self.keys = k.new_keys()
        headings = plane.atomic_actions
        self.lib[:len(headings)] = headings
        self.counters[k.LIB_N] = len(headings)
        self._index_library()
        self.gen = np.random.Generator(np.random.PCG64(seed))
        self.block = np.empty(BLOCK, np.float64)
        self.pos = np.array([BLOCK], np.int64)
        self.trail = np.empty((max_decisions + 1, 2), np.float64)
        self.episodes = 0

    def _index_library(self) -> None:
        k.index_library(self.lib, int(self.counters[k.LIB_N]), self.lib_keys, self.keys, self.learner.tilings,
                        ANGLE_SECTORS, self.plane.step_length)

    @property
    def dropped(self) -> int:
        """Discoveries dropped because a set was full (SET_CAPACITY) or the library was (LIBRARY)."""
        return int(self.counters[k.DROPPED])

    def advance(self, episodes: int) -> list[tuple[Any, ...]]:
        """The next ``episodes`` episodes' metric rows (METRIC_FIELDS order)."""
        out = np.zeros((episodes, len(METRIC_FIELDS)), np.float64)
        k.run(self.occ, self.fp, self.ip, self.w, self.lib, self.lib_keys, self.keys, self.sets, self.set_n,
              self.counters, self.gen, self.block, self.pos, self.episodes, episodes, out, self.trail)
        self.episodes += episodes
        return array_metric_rows(out)

    def greedy_path(self) -> list[Point]:
        """The greedy rollout from the start now (the same as after the last episode)."""
        _, _, n = k.rollout(self.occ, self.fp, self.ip, self.w, self.lib, self.lib_keys, self.sets, self.set_n,
                            self.trail)
        return [(float(x), float(y)) for x, y in self.trail[:n]]

    def discovered(self) -> np.ndarray:
        """The library's discovered displacements (dx, dy), in the order found (headings left out)."""
        return self.lib[self.plane.headings:int(self.counters[k.LIB_N])].copy()

    STATE = ("w", "set_n", "counters", "block", "pos")

    def state(self) -> dict[str, Any]:
        """Everything the next episodes depend on (the sets and the library only as far as they are used)."""
        used = int(self.counters[k.LIB_N])
        widest = max(1, int(self.set_n.max()))
        return {**{name: getattr(self, name).copy() for name in self.STATE}, "lib": self.lib[:used].copy(),
                "sets": self.sets[:, :widest].copy(), "generator": self.gen.bit_generator.state,
                "episodes": self.episodes}

    def restore(self, state: dict[str, Any]) -> None:
        for name in self.STATE:
            getattr(self, name)[...] = state[name]
        self.lib[:len(state["lib"])] = state["lib"]
        self.sets[:, :state["sets"].shape[1]] = state["sets"]
        self.keys = k.new_keys()
        self._index_library()
        self.gen.bit_generator.state = state["generator"]
        self.episodes = int(state["episodes"])
