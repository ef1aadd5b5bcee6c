"""The readable twin of the compiled continuous run (kernel.py): linear Sarsa / Sarsa-AD over the same hashed tile
coding, on the readable world (world.py: the shapely oracle), step for step in the same order, to the same bits.

``ReadableRun`` has the compiled run's interface (``advance``, ``greedy_path``, ``state``, ``restore``), so the
experiment runner runs it for ``engine: reference``; tests/core/test_continuous.py holds the two equal, episode by
episode. It is slow (pure Python: about 3,200 decisions/s on G1, 190 times fewer than the kernel's): it is the
specification the kernel is held to.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..learners.config import LearnerConfig
from ..maps import potential
from ..rng import RandomStream
from ..worlds.discovery import discovered_value, passes_potential_test
from ..worlds.environment import METRIC_FIELDS, METRIC_TYPES
from ..worlds.greedy import FAILED, NOT_EVALUATED, REACHED, greedy_due
from .features import ANGLE_SECTORS, WEIGHT_BITS
from .moves import SAME_ACTION, point_key
from .oracle import SegmentOracle
from .plane import Plane, Point
from .run import LIBRARY, SET_CAPACITY, regions
from .world import move

_U64 = (1 << 64) - 1
_M1, _M2 = 0xBF58476D1CE4E5B9, 0x94D049BB133111EB
_K = (0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9, 0x27D4EB2F165667C5)


def feature(t: int, tx: int, ty: int, key: int, mask: int) -> int:
    """features.feature over Python ints: splitmix64's finaliser of the tiling, tile and action key."""
    h = (t * _K[0] + (tx & 0xFFFFFFFF) * _K[1] + (ty & 0xFFFFFFFF) * _K[2] + key * _K[3]) & _U64
    h = ((h ^ (h >> 30)) * _M1) & _U64
    h = ((h ^ (h >> 27)) * _M2) & _U64
    return (h ^ (h >> 31)) & mask


def state_tile(t: int, tilings: int, width: float, x: float, y: float) -> tuple[int, int]:
    ox = width * ((t * 1) % tilings) / tilings
    oy = width * ((t * 3) % tilings) / tilings
    return math.floor((x + ox) / width), math.floor((y + oy) / width)


def displacement_key(t: int, tilings: int, sectors: int, step: float, dx: float, dy: float) -> int:
    angle = math.atan2(dy, dx)
    if angle < 0.0:
        angle += 2.0 * math.pi
    sector = math.floor(angle / (2.0 * math.pi) * sectors + t / tilings) % sectors
    band = math.floor(math.sqrt(dx * dx + dy * dy) / step + t / tilings)
    return sector * 65536 + band


def follow(start: Point, greedy_move: Callable[[Point], tuple[Point, float, bool]],
           cap: int) -> tuple[float, int, list[Point]]:
    """A greedy rollout of the continuous runs (their kernels' ``rollout``): (length, REACHED or FAILED, the points),
    ended by the goal, a point it has been at (to a micrometre), a decision that moved nothing, or the cap."""
    p = start
    trail, seen, length = [p], {point_key(*p)}, 0.0
    while True:
        p, distance, reached = greedy_move(p)
        length += distance
        trail.append(p)
        if reached:
            return length, REACHED, trail
        key = point_key(*p)
        if distance == 0.0 or key in seen or len(trail) - 1 >= cap:
            return length, FAILED, trail
        seen.add(key)


class InParts:
    """A readable run's interface for the runner, from its ``_episode``, its ``_rollout`` and the ``STATE`` it goes
    on from: the compiled runs' (advance, greedy_path, state, restore)."""

    STATE: tuple[str, ...] = ()
    episodes: int
    total: int
    every: int
    new_total: int
    steps: int

    def _episode(self) -> tuple[Any, ...]:
        raise NotImplementedError

    def _rollout(self) -> tuple[float, int, list[Point]]:
        raise NotImplementedError

    def _row(self, path: float, decisions: int, complexity: int, ret: float, reached: bool) -> tuple[Any, ...]:
        """The ended episode's metric row, with the greedy rollout its schedule names (the kernels' write_metrics)."""
        greedy_length, greedy_reached = 0.0, NOT_EVALUATED
        if greedy_due(self.episodes, self.total, self.every):
            greedy_length, greedy_reached, _ = self._rollout()
        row = (self.episodes, path, decisions, complexity, self.new_total, ret, self.steps, not reached, greedy_length,
               greedy_reached, float(greedy_reached))
        self.episodes += 1
        return tuple(METRIC_TYPES[name](value) for name, value in zip(METRIC_FIELDS, row, strict=True))

    def advance(self, episodes: int) -> list[tuple[Any, ...]]:
        """The next ``episodes`` episodes' metric rows (METRIC_FIELDS order)."""
        return [self._episode() for _ in range(episodes)]

    def greedy_path(self) -> list[Point]:
        return self._rollout()[2]

    def state(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.STATE}

    def restore(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)


class ReadableRun(InParts):
    """One run of linear Sarsa / Sarsa-AD on ``plane``, readable (kernel.py says the algorithm)."""

    STATE = ("w", "library", "keys", "sets", "new_total", "steps", "dropped", "rng", "episodes")

    def __init__(self, plane: Plane, learner: LearnerConfig, max_decisions: int, seed: np.random.SeedSequence,
                 episodes: int = 0, greedy_every: int = 0) -> None:
        self.plane, self.learner, self.max_decisions = plane, learner, max_decisions
        self.total, self.every = episodes, greedy_every
        self.oracle = SegmentOracle(plane)
        self.everywhere = learner.action_scope == "everywhere"
        self.ncx, self.ncy = regions(plane, learner)
        self.mask = (1 << WEIGHT_BITS) - 1
        self.w = np.zeros(1 << WEIGHT_BITS, np.float64)
        self.library: list[tuple[float, float]] = [(float(dx), float(dy)) for dx, dy in plane.atomic_actions]
        self.keys = {point_key(*d): a for a, d in enumerate(self.library)}
        self.sets: dict[int, list[int]] = {}
        self.new_total = self.steps = self.dropped = 0
        self.rng = RandomStream(seed)
        self.episodes = 0

    # --- values ----------------------------------------------------------------------------------------------

    def _region(self, p: Point) -> int:
        if self.everywhere:
            return 0
        plane = self.plane
        cx = min(max(math.floor((p[0] - plane.origin[0]) / plane.step_length), 0), self.ncx - 1)
        cy = min(max(math.floor((p[1] - plane.origin[1]) / plane.step_length), 0), self.ncy - 1)
        return cx * self.ncy + cy

    def actions(self, p: Point) -> list[int]:
        """The action ids of p: the headings, then its region's discoveries in the order found."""
        return list(range(self.plane.headings)) + self.sets.get(self._region(p), [])

    def features(self, p: Point, a: int) -> list[int]:
        """The weight indices of action ``a`` at p, one per tiling."""
        plane, tilings = self.plane, self.learner.tilings
        width = self.learner.tile_width * plane.step_length
        out = []
        for t in range(tilings):
            tx, ty = state_tile(t, tilings, width, p[0] - plane.origin[0], p[1] - plane.origin[1])
            if self.learner.approximator == "per-action":
                key = a
            else:
                key = displacement_key(t, tilings, ANGLE_SECTORS, plane.step_length, *self.library[a])
            out.append(feature(t, tx, ty, key, self.mask))
        return out

    def value(self, p: Point, idx: list[int]) -> float:
        q = potential(p, self.plane.goal)
        for i in idx:
            q += float(self.w[i])
        return q

    def _back_up(self, p: Point, idx: list[int], target: float) -> None:
        now = self.value(p, idx)
        step = self.learner.alpha / self.learner.tilings
        for i in idx:  # one at a time: two tilings that hash alike add twice, as in the kernel
            self.w[i] += step * (target - now)

    # --- discovery ---------------------------------------------------------------------------------------------

    def _discover(self, states: list[Point], rewards: list[float], chosen: list[int], end: int, q3_known: bool) -> int:
        learner, plane = self.learner, self.plane
        if learner.discovery == "none" or end < 2:
            return 0
        s1, s2, s3 = states[end - 2], states[end - 1], states[end]
        d = (s3[0] - s1[0], s3[1] - s1[1])
        dkey = point_key(*d)
        if dkey == 0 or not self.oracle.feasible(s1, s3):
            return 0
        near = (SAME_ACTION * plane.step_length) ** 2
        if any((self.library[a][0] - d[0]) ** 2 + (self.library[a][1] - d[1]) ** 2 < near for a in self.actions(s1)):
            return 0
        known = self.keys.get(dkey, -1)
        c13 = math.sqrt(d[0] * d[0] + d[1] * d[1])
        if learner.discovery == "potential" and not passes_potential_test(
                learner.gamma, learner.delta, c13, potential(s3, plane.goal),
                math.sqrt((s2[0] - s1[0]) ** 2 + (s2[1] - s1[1]) ** 2), potential(s2, plane.goal)):
            return 0
        region = self.sets.setdefault(self._region(s1), [])
        if len(region) == SET_CAPACITY or (known < 0 and len(self.library) == LIBRARY):
            self.dropped += 1
            return 0
        a = known
        if a < 0:
            a = len(self.library)
            self.library.append(d)
            self.keys[dkey] = a
        region.append(a)
        if learner.approximator == "per-action" and known < 0:
            q3 = self.value(s3, self.features(s3, chosen[end])) if q3_known else 0.0
            target = discovered_value(rewards[end - 2], rewards[end - 1], learner.gamma, c13, q3)
            idx = self.features(s1, a)
            now = self.value(s1, idx)
            for i in idx:
                self.w[i] += (target - now) / learner.tilings
        return 1

    # --- episodes ----------------------------------------------------------------------------------------------

    def _episode(self) -> tuple[Any, ...]:
        learner, plane = self.learner, self.plane
        p = plane.start
        states: list[Point] = []
        rewards: list[float] = []
        chosen: list[int] = []
        path, ret, decisions, complexity, reached, last_reward = 0.0, 0.0, 0, 0, False, 0.0
        while True:
            states.append(p)
            if len(states) > 1:
                rewards.append(last_reward)
            if reached or decisions >= self.max_decisions:
                if reached and len(states) >= 2:
                    prev = len(states) - 2
                    self._back_up(states[prev], self.features(states[prev], chosen[prev]), rewards[prev])
                    self.new_total += self._discover(states, rewards, chosen, prev, True)
                    if learner.test_final_window:
                        self.new_total += self._discover(states, rewards, chosen, len(states) - 1, False)
                break
            actions = self.actions(p)
            values = [self.value(p, self.features(p, a)) for a in actions]
            if self.rng.uniform() < learner.epsilon:
                i = self.rng.index(len(actions))
            else:
                best = max(values)
                ties = [k for k, v in enumerate(values) if v == best]
                i = ties[0] if len(ties) == 1 else ties[self.rng.index(len(ties))]
            chosen.append(actions[i])
            decisions += 1
            complexity += len(actions)
            if len(states) >= 2:
                prev = len(states) - 2
                d = self.library[chosen[prev]]
                target = rewards[prev] + learner.gamma ** math.sqrt(d[0] * d[0] + d[1] * d[1]) * values[i]
                self._back_up(states[prev], self.features(states[prev], chosen[prev]), target)
                self.new_total += self._discover(states, rewards, chosen, prev, True)
            p, distance, reached = move(self.oracle, p, self.library[actions[i]])
            path += distance
            last_reward = 1.0 if reached else 0.0
            ret += last_reward
            self.steps += 1
        return self._row(path, decisions, complexity, ret, reached)

    def _rollout(self) -> tuple[float, int, list[Point]]:
        def greedy_move(p: Point) -> tuple[Point, float, bool]:
            actions = self.actions(p)
            values = [self.value(p, self.features(p, a)) for a in actions]
            q, distance, reached = move(self.oracle, p, self.library[actions[values.index(max(values))]])
            return q, distance, reached

        return follow(self.plane.start, greedy_move, self.max_decisions)

