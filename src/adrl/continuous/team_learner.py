"""The readable twin of the compiled pushing team (team_kernel.py): JAL / JAL-AD over the same hashed tile coding, on
the readable world (world.move with the shapely oracle), step for step in the same order, to the same bits.

``ReadableTeam`` has the compiled team's interface, so ``engine: reference`` runs it; tests/core/test_continuous_team.py
holds the two equal episode by episode. It is the specification the kernel is held to, and slow.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..learners.config import LearnerConfig
from ..maps import potential
from ..rng import RandomStream
from ..worlds.discovery import discovered_value, passes_potential_test
from .features import ANGLE_SECTORS, WEIGHT_BITS
from .learner import InParts, displacement_key, feature, follow, state_tile
from .moves import SAME_ACTION, point_key
from .oracle import SegmentOracle
from .plane import Plane, Point
from .run import regions
from .team import BLOCKED_REWARD, PUSHES, combine
from .team_discovery import KEY_BASE
from .team_run import PUSH_LIBRARY, PUSH_SLOTS
from .world import move

Push = tuple[int, int]


class ReadableTeam(InParts):
    """One run of JAL / JAL-AD by ``len(seeds)`` agents pushing a box on ``plane``, readable."""

    STATE = ("w", "pushes", "sets", "counts", "new_total", "steps", "dropped", "rngs", "episodes")

    def __init__(self, plane: Plane, learner: LearnerConfig, max_decisions: int, seeds: list[np.random.SeedSequence],
                 episodes: int = 0, greedy_every: int = 0) -> None:
        self.plane, self.learner, self.max_decisions = plane, learner, max_decisions
        self.n, self.total, self.every = len(seeds), episodes, greedy_every
        self.oracle = SegmentOracle(plane)
        self.everywhere = learner.action_scope == "everywhere"
        self.ncx, self.ncy = regions(plane, learner)
        self.mask = (1 << WEIGHT_BITS) - 1
        self.w = np.zeros((self.n, 1 << WEIGHT_BITS), np.float64)
        self.pushes: list[Push] = list(PUSHES)
        self.sets: dict[int, list[list[int]]] = {}
        """Per region, each agent's push ids (A0's five first)."""
        self.counts: dict[int, list[list[list[float]]]] = {}
        """Per region, [observer][agent][slot]: how often the observer saw the agent push its slot-th push."""
        self.new_total = self.steps = self.dropped = 0
        self.rngs = [RandomStream(s) for s in seeds]
        self.episodes = 0

    def _region(self, p: Point) -> int:
        if self.everywhere:
            return 0
        plane = self.plane
        cx = min(max(math.floor((p[0] - plane.origin[0]) / plane.step_length), 0), self.ncx - 1)
        cy = min(max(math.floor((p[1] - plane.origin[1]) / plane.step_length), 0), self.ncy - 1)
        return cx * self.ncy + cy

    def _sets(self, c: int) -> list[list[int]]:
        if c not in self.sets:
            self.sets[c] = [list(range(len(PUSHES))) for _ in range(self.n)]
            self.counts[c] = [[[1.0] * len(PUSHES) for _ in range(self.n)] for _ in range(self.n)]
        return self.sets[c]

    def _vector(self, ids: list[int]) -> tuple[float, float]:
        dx, dy = 0.0, 0.0
        for push in ids:
            axis, count = self.pushes[push]
            if axis == 0:
                dx += count * self.plane.step_length
            else:
                dy += count * self.plane.step_length
        return dx, dy

    def _features(self, p: Point, ids: list[int]) -> list[int]:
        plane, tilings = self.plane, self.learner.tilings
        width = self.learner.tile_width * plane.step_length
        key = sum(push * KEY_BASE ** i for i, push in enumerate(ids))
        dx, dy = self._vector(ids)
        out = []
        for t in range(tilings):
            tx, ty = state_tile(t, tilings, width, p[0] - plane.origin[0], p[1] - plane.origin[1])
            akey = key if self.learner.approximator == "per-action" else displacement_key(
                t, tilings, ANGLE_SECTORS, plane.step_length, dx, dy)
            out.append(feature(t, tx, ty, akey, self.mask))
        return out

    def _value(self, agent: int, p: Point, idx: list[int]) -> float:
        q = potential(p, self.plane.goal)
        for i in idx:
            q += float(self.w[agent, i])
        return q

    def _joints(self, p: Point) -> tuple[int, list[tuple[list[int], list[int]]], list[list[float]]]:
        """p's region, its joint actions (slots, push ids; agent 0 varying slowest), and each agent's Q of each."""
        c = self._region(p)
        sets = self._sets(c)
        joints: list[tuple[list[int], list[int]]] = [([], [])]
        for own in sets:
            joints = [([*slots, s], [*ids, own[s]]) for slots, ids in joints for s in range(len(own))]
        features = [self._features(p, ids) for _, ids in joints]
        return c, joints, [[self._value(agent, p, idx) for idx in features] for agent in range(self.n)]

    def _expected(self, c: int, agent: int, joints: list[tuple[list[int], list[int]]], q: list[float]) -> list[float]:
        counts = self.counts[c][agent]
        sums = [sum(counts[k][:len(self.sets[c][k])]) for k in range(self.n)]
        own = len(self.sets[c][agent])
        num, den = [0.0] * own, [0.0] * own
        for (slots, _), value in zip(joints, q, strict=True):
            weight = 1.0
            for k in range(self.n):
                if k != agent:
                    weight *= counts[k][slots[k]] / sums[k]
            num[slots[agent]] += weight * value
            den[slots[agent]] += weight
        return [num[a] / den[a] for a in range(own)]

    def _choose(self, agent: int, ev: list[float], greedy: bool) -> int:
        rng = self.rngs[agent]
        if not greedy and rng.uniform() < self.learner.epsilon:
            return rng.index(len(ev))
        best = max(ev)
        ties = [a for a, v in enumerate(ev) if v == best]
        return ties[0] if greedy or len(ties) == 1 else ties[rng.index(len(ties))]

    def _step(self, p: Point, ids: list[int]) -> tuple[Point, float, bool, float, float]:
        d = self._vector(ids)
        q, distance, reached = move(self.oracle, p, d)
        moved = d[0] != 0.0 or d[1] != 0.0
        reward = 1.0 if reached else (BLOCKED_REWARD if moved and distance == 0.0 else 0.0)
        return q, distance, reached, reward, math.sqrt(d[0] * d[0] + d[1] * d[1])

    def _push_id(self, push: Push) -> int:
        if push in self.pushes:
            return self.pushes.index(push)
        if len(self.pushes) == PUSH_LIBRARY:
            return -1
        self.pushes.append(push)
        return len(self.pushes) - 1

    def _discover(self, states: list[Point], rewards: list[float], chosen: list[list[int]], end: int,
                  q3_known: bool) -> int:
        learner, plane = self.learner, self.plane
        if learner.discovery == "none" or end < 2:
            return 0
        s1, s2, s3 = states[end - 2], states[end - 1], states[end]
        d = (s3[0] - s1[0], s3[1] - s1[1])
        if point_key(*d) == 0:
            return 0
        combined = []
        for i in range(self.n):
            push = combine(self.pushes[chosen[end - 2][i]], self.pushes[chosen[end - 1][i]])
            if push is None:
                return 0
            pid = self._push_id(push)
            if pid < 0:
                self.dropped += 1
                return 0
            combined.append(pid)
        sx, sy = self._vector(combined)
        if (sx - d[0]) ** 2 + (sy - d[1]) ** 2 >= (SAME_ACTION * plane.step_length) ** 2:
            return 0
        if not self.oracle.feasible(s1, s3):
            return 0
        c1 = self._region(s1)
        sets = self._sets(c1)
        if all(combined[i] in sets[i] for i in range(self.n)):
            return 0
        c13 = math.sqrt(d[0] * d[0] + d[1] * d[1])
        if learner.discovery == "potential" and not passes_potential_test(
                learner.gamma, learner.delta, c13, potential(s3, plane.goal),
                math.sqrt((s2[0] - s1[0]) ** 2 + (s2[1] - s1[1]) ** 2), potential(s2, plane.goal)):
            return 0
        added = 0
        for i in range(self.n):
            if combined[i] in sets[i]:
                continue
            if len(sets[i]) == PUSH_SLOTS:
                self.dropped += 1
                return added
            sets[i].append(combined[i])
            for observer in range(self.n):
                self.counts[c1][observer][i].append(1.0)
            added += 1
        if learner.approximator == "per-action":
            idx = self._features(s1, combined)
            for agent in range(self.n):
                q3 = self._value(agent, s3, self._features(s3, chosen[end])) if q3_known else 0.0
                target = discovered_value(rewards[end - 2], rewards[end - 1], learner.gamma, c13, q3)
                now = self._value(agent, s1, idx)
                for i in idx:
                    self.w[agent, i] += (target - now) / learner.tilings
        return added

    def _back_up(self, agent: int, p: Point, ids: list[int], target: float) -> None:
        idx = self._features(p, ids)
        now = self._value(agent, p, idx)
        step = self.learner.alpha / self.learner.tilings
        for i in idx:
            self.w[agent, i] += step * (target - now)

    def _episode(self) -> tuple[Any, ...]:
        learner = self.learner
        p = self.plane.start
        states: list[Point] = []
        rewards: list[float] = []
        chosen: list[list[int]] = []
        durations: list[float] = []
        path, ret, decisions, complexity, reached, last_reward = 0.0, 0.0, 0, 0, False, 0.0
        while True:
            states.append(p)
            if len(states) > 1:
                rewards.append(last_reward)
            if reached or decisions >= self.max_decisions:
                if reached and len(states) >= 2:
                    prev = len(states) - 2
                    for agent in range(self.n):
                        self._back_up(agent, states[prev], chosen[prev], rewards[prev])
                    self.new_total += self._discover(states, rewards, chosen, prev, True)
                    if learner.test_final_window:
                        self.new_total += self._discover(states, rewards, chosen, len(states) - 1, False)
                break
            c, joints, q = self._joints(p)
            slots = [self._choose(agent, self._expected(c, agent, joints, q[agent]), False) for agent in range(self.n)]
            j = next(index for index, (js, _) in enumerate(joints) if js == slots)
            ids = joints[j][1]
            chosen.append(ids)
            complexity += sum(len(own) for own in self.sets[c])
            decisions += 1
            for agent in range(self.n):
                for k in range(self.n):
                    if k != agent:
                        self.counts[c][agent][k][slots[k]] += 1.0
            if len(states) >= 2:
                prev = len(states) - 2
                for agent in range(self.n):
                    self._back_up(agent, states[prev], chosen[prev],
                                  rewards[prev] + learner.gamma ** durations[prev] * q[agent][j])
                self.new_total += self._discover(states, rewards, chosen, prev, True)
            p, distance, reached, last_reward, duration = self._step(p, ids)
            durations.append(duration)
            path += distance
            ret += last_reward
            self.steps += 1
        return self._row(path, decisions, complexity, ret, reached)

    def _rollout(self) -> tuple[float, int, list[Point]]:
        def greedy_move(p: Point) -> tuple[Point, float, bool]:
            c, joints, q = self._joints(p)
            slots = [self._choose(agent, self._expected(c, agent, joints, q[agent]), True) for agent in range(self.n)]
            ids = next(js_ids for js, js_ids in joints if js == slots)
            moved, distance, reached, _, _ = self._step(p, ids)
            return moved, distance, reached

        return follow(self.plane.start, greedy_move, self.max_decisions)

