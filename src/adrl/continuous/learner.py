"""The readable learner of the continuous runs (the compiled run's twin, kernel.py): linear Sarsa / Sarsa-AD over
the same hashed tile coding, as the step protocol drives a learner (adrl/protocol/learner.py), step for step in
the kernel's order, to the same bits.

``PlaneSarsa`` is what the agent node hosts on a continuous task, and what ``ReadableRun`` (readable_run.py) runs
in-process for ``engine: reference``; tests/core/test_continuous.py holds it equal to the kernel, episode by
episode. It is slow (pure Python: a few thousand decisions/s on G1): it is the specification the kernel is held to.
The hashing below is the team's too (team_learner.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..learners.config import LearnerConfig
from ..maps import potential
from ..rng import RandomStream
from ..worlds.discovery import discovered_value
from ..worlds.environment import Discovery, StateObservation
from ..worlds.greedy import Rollout
from .features import ANGLE_SECTORS, WEIGHT_BITS
from .moves import point_key
from .plane import Point
from .plane_task import Component, JointAction, PlaneTask
from .run import LIBRARY, SET_CAPACITY
from .world import ActionLibrary, Displacement, discover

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
    ended by the goal, a point it has been at (to a micrometre), a decision that moved nothing, or the cap: the
    rules of adrl/worlds/greedy.py's ``Rollout``, which the step protocol follows too."""
    rollout = Rollout(start, None, cap, True, key=lambda p: point_key(*p))  # type: ignore[arg-type]
    while not rollout.ended:
        p, distance, reached = greedy_move(rollout.state)
        rollout.advance(p, distance, distance == 0.0, reached)  # type: ignore[arg-type]
    return rollout.length, rollout.reached, rollout.path  # type: ignore[return-value]


class PlaneSarsa:
    """Linear Sarsa / Sarsa-AD of one robot on a plane it knows only by its task (no obstacles: the cost oracle
    answers for them), as the step protocol drives it: ``act`` chooses at a state (values before the update, as
    Sarsa's target needs), backs up the previous decision and tests the window that ended there; what that finds
    is reported with the next answer (``learn``), as the kernel offers it from the next decision on."""

    STATE = ("w", "library", "ids", "sets", "dropped", "rng", "_states", "_rewards", "_chosen", "_found")

    def __init__(self, task: PlaneTask, agent: int, config: LearnerConfig, cost: Callable[[Point, Point], float],
                 rng: RandomStream) -> None:
        self.task, self.agent, self.learner, self.cost, self.rng = task, agent, config, cost, rng
        self.sets = ActionLibrary(task, config.action_scope == "everywhere")
        """This learner's own sets: the headings and its discoveries, by region."""
        self.library: list[Displacement] = list(self.sets.headings)
        """Every action it holds, by id (the per-action design's weights are the id's)."""
        self.ids = {d: a for a, d in enumerate(self.library)}
        self.mask = (1 << WEIGHT_BITS) - 1
        self.w = np.zeros(1 << WEIGHT_BITS, np.float64)
        self.dropped = 0
        """Discoveries dropped because a set (SET_CAPACITY) or the library (LIBRARY) was full."""
        self._states: list[Point] = []
        self._rewards: list[float] = []
        self._chosen: list[int] = []
        self._found: list[Discovery] = []

    # --- values ----------------------------------------------------------------------------------------------

    def features(self, p: Point, a: int) -> list[int]:
        """The weight indices of action ``a`` at p, one per tiling."""
        task, tilings = self.task, self.learner.tilings
        width = self.learner.tile_width * task.step_length
        out = []
        for t in range(tilings):
            tx, ty = state_tile(t, tilings, width, p[0] - task.origin[0], p[1] - task.origin[1])
            if self.learner.approximator == "per-action":
                key = a
            else:
                key = displacement_key(t, tilings, ANGLE_SECTORS, task.step_length, *self.library[a])
            out.append(feature(t, tx, ty, key, self.mask))
        return out

    def value(self, p: Point, idx: list[int]) -> float:
        q = potential(p, self.task.goal)
        for i in idx:
            q += float(self.w[i])
        return q

    def _values(self, p: Point) -> tuple[list[int], list[float]]:
        """p's action ids (headings, then its region's discoveries in the order found) and their values."""
        actions = [self.ids[d] for d in self.sets.actions(p)]
        return actions, [self.value(p, self.features(p, a)) for a in actions]

    def _back_up(self, p: Point, idx: list[int], target: float) -> None:
        now = self.value(p, idx)
        step = self.learner.alpha / self.learner.tilings
        for i in idx:  # one at a time: two tilings that hash alike add twice, as in the kernel
            self.w[i] += step * (target - now)

    # --- the step protocol -------------------------------------------------------------------------------------

    def act(self, obs: StateObservation) -> Component:
        learner, p = self.learner, obs.state
        if obs.step == 0:
            self._states, self._rewards, self._chosen = [], [], []
        else:
            self._rewards.append(obs.reward)
        self._states.append(p)
        actions, values = self._values(p)
        if self.rng.uniform() < learner.epsilon:
            i = self.rng.index(len(actions))
        else:
            best = max(values)
            ties = [k for k, v in enumerate(values) if v == best]
            i = ties[0] if len(ties) == 1 else ties[self.rng.index(len(ties))]
        self._chosen.append(actions[i])
        if len(self._states) >= 2:
            prev = len(self._states) - 2
            d = self.library[self._chosen[prev]]
            target = self._rewards[prev] + learner.gamma ** math.sqrt(d[0] * d[0] + d[1] * d[1]) * values[i]
            self._back_up(self._states[prev], self.features(self._states[prev], self._chosen[prev]), target)
            self._found = self._discover(obs, prev, True)
        return self.library[actions[i]]

    def learn(self, joint: JointAction) -> list[Discovery]:
        """What the last ``act`` discovered (it backed the decision up already)."""
        found, self._found = self._found, []
        return found

    def finish(self, obs: StateObservation) -> list[Discovery]:
        """At the goal, the last decision's update and its windows' tests; a truncated episode learns no more."""
        if not obs.terminal or obs.step == 0:
            return []
        self._rewards.append(obs.reward)
        self._states.append(obs.state)
        prev = len(self._states) - 2
        self._back_up(self._states[prev], self.features(self._states[prev], self._chosen[prev]), self._rewards[prev])
        found = self._discover(obs, prev, True)
        if self.learner.test_final_window:
            found += self._discover(obs, prev + 1, False)
        return found

    def greedy_component(self, state: Point) -> Component:
        actions, values = self._values(state)
        return self.library[actions[values.index(max(values))]]

    # --- discovery ---------------------------------------------------------------------------------------------

    def _feasible(self, p: Point, q: Point) -> bool:
        return math.isfinite(self.cost(p, q))

    def _discover(self, obs: StateObservation, end: int, q3_known: bool) -> list[Discovery]:
        """The window ending at decision ``end``: its discovery (world.discover's test), offered in s1's region."""
        learner, states = self.learner, self._states
        if learner.discovery == "none" or end < 2:
            return []
        s1, s2, s3 = states[end - 2], states[end - 1], states[end]
        d = discover(self._feasible, self.sets, learner.discovery, learner.gamma, learner.delta, s1, s2, s3)
        if d is None:
            return []
        known = self.ids.get(self.sets.distinct.get(point_key(*d), d), -1)
        if len(self.sets.found.get(self.sets.region(s1), ())) == SET_CAPACITY or (
                known < 0 and len(self.library) == LIBRARY):
            self.dropped += 1
            return []
        d = self.sets.add(s1, d)
        if known < 0:
            self.ids[d] = len(self.library)
            self.library.append(d)
            if learner.approximator == "per-action":
                rewards = self._rewards
                q3 = self.value(s3, self.features(s3, self._chosen[end])) if q3_known else 0.0
                c13 = math.sqrt(d[0] * d[0] + d[1] * d[1])
                target = discovered_value(rewards[end - 2], rewards[end - 1], learner.gamma, c13, q3)
                idx = self.features(s1, self.ids[d])
                now = self.value(s1, idx)
                for i in idx:
                    self.w[i] += (target - now) / learner.tilings
        return [Discovery(self.agent, obs.episode, obs.step, s1, (d,))]  # type: ignore[arg-type]

    # --- checkpoints -------------------------------------------------------------------------------------------

    def state(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.STATE}

    def restore(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
