"""The readable twin of the compiled pushing team (team_kernel.py): JAL / JAL-AD over the same hashed tile coding, as
the step protocol drives a team of learners, step for step in the kernel's order, to the same bits.

``PlaneJal`` is one agent: its own weights, its own counts of the others' pushes and its own random stream, and
the team's shared knowledge kept by each (the pushes found, each agent's pushes per region: the window's test
depends on no agent's values, so every agent finds the same). What the agent node hosts on a pushing team's
plane, and what ``ReadableTeam`` runs in-process for ``engine: reference``; tests/core/test_continuous_team.py holds
the team equal to the kernel episode by episode. It is the specification the kernel is held to, and slow.

An agent learns the team's joint action only with the next state, so the update the kernel makes at a decision
(the previous decision backed up toward the joint action just chosen, then the window's test) is made here when
that joint action arrives (``learn``), before the next choice: the same numbers in the same order.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..learners.config import LearnerConfig
from ..maps import potential
from ..rng import RandomStream
from ..worlds.discovery import discovered_value, passes_potential_test
from ..worlds.environment import Discovery, StateObservation
from .environment import PlaneTeamEnvironment
from .features import ANGLE_SECTORS, WEIGHT_BITS
from .learner import displacement_key, feature, state_tile
from .moves import SAME_ACTION, point_key
from .plane import Plane, Point
from .plane_task import Component, JointAction, PlaneTask, plane_task
from .readable_run import ProtocolRun
from .tasks import TEAM_TASK
from .team import PUSH_SLOTS, PUSHES, combine, push_vector
from .team_discovery import KEY_BASE
from .team_run import PUSH_LIBRARY
from .world import ActionLibrary

Push = tuple[int, int]
Joints = list[tuple[list[int], list[int]]]
"""A region's joint actions: (each agent's slot, each agent's push id), agent 0 varying slowest."""


class PlaneJal:
    """One agent of a team pushing a box on a plane, JAL / JAL-AD with linear function approximation."""

    def __init__(self, task: PlaneTask, agent: int, config: LearnerConfig, cost: Callable[[Point, Point], float],
                 rng: RandomStream) -> None:
        self.task, self.agent, self.learner, self.cost, self.rng = task, agent, config, cost, rng
        self.n = task.num_agents
        self.regions = ActionLibrary(task, config.action_scope == "everywhere")
        """Only its regions are used here: a push set is per region, as a displacement's is."""
        self.mask = (1 << WEIGHT_BITS) - 1
        self.w = np.zeros(1 << WEIGHT_BITS, np.float64)
        self.pushes: list[Push] = list(PUSHES)
        self.sets: dict[int, list[list[int]]] = {}
        """Per region, each agent's push ids (A0's five first)."""
        self.counts: dict[int, list[list[float]]] = {}
        """Per region, [agent][slot]: how often this agent saw the other push its slot-th push (from 1)."""
        self.dropped = 0
        self._states: list[Point] = []
        self._rewards: list[float] = []
        self._chosen: list[list[int]] = []
        self._durations: list[float] = []
        self._at: tuple[int, Joints, list[float]] | None = None
        """The last state's region, joint actions and this agent's values of them (the backup's target)."""

    # --- values ----------------------------------------------------------------------------------------------

    def _sets(self, c: int) -> list[list[int]]:
        if c not in self.sets:
            self.sets[c] = [list(range(len(PUSHES))) for _ in range(self.n)]
            self.counts[c] = [[1.0] * len(PUSHES) for _ in range(self.n)]
        return self.sets[c]

    def _vector(self, ids: list[int]) -> tuple[float, float]:
        return push_vector([self.pushes[i] for i in ids], self.task.step_length)

    def _features(self, p: Point, ids: list[int]) -> list[int]:
        task, tilings = self.task, self.learner.tilings
        width = self.learner.tile_width * task.step_length
        key = sum(push * KEY_BASE ** i for i, push in enumerate(ids))
        dx, dy = self._vector(ids)
        out = []
        for t in range(tilings):
            tx, ty = state_tile(t, tilings, width, p[0] - task.origin[0], p[1] - task.origin[1])
            akey = key if self.learner.approximator == "per-action" else displacement_key(
                t, tilings, ANGLE_SECTORS, task.step_length, dx, dy)
            out.append(feature(t, tx, ty, akey, self.mask))
        return out

    def _value(self, p: Point, idx: list[int]) -> float:
        q = potential(p, self.task.goal)
        for i in idx:
            q += float(self.w[i])
        return q

    def _joints(self, p: Point) -> tuple[int, Joints, list[float]]:
        """p's region, its joint actions and this agent's Q of each."""
        c = self.regions.region(p)
        joints: Joints = [([], [])]
        for own in self._sets(c):
            joints = [([*slots, s], [*ids, own[s]]) for slots, ids in joints for s in range(len(own))]
        return c, joints, [self._value(p, self._features(p, ids)) for _, ids in joints]

    def _expected(self, c: int, joints: Joints, q: list[float]) -> list[float]:
        counts = self.counts[c]
        sums = [sum(counts[k][:len(self.sets[c][k])]) for k in range(self.n)]
        own = len(self.sets[c][self.agent])
        num, den = [0.0] * own, [0.0] * own
        for (slots, _), value in zip(joints, q, strict=True):
            weight = 1.0
            for k in range(self.n):
                if k != self.agent:
                    weight *= counts[k][slots[k]] / sums[k]
            num[slots[self.agent]] += weight * value
            den[slots[self.agent]] += weight
        return [num[a] / den[a] for a in range(own)]

    def _choose(self, ev: list[float], greedy: bool) -> int:
        rng = self.rng
        if not greedy and rng.uniform() < self.learner.epsilon:
            return rng.index(len(ev))
        best = max(ev)
        ties = [a for a, v in enumerate(ev) if v == best]
        return ties[0] if greedy or len(ties) == 1 else ties[rng.index(len(ties))]

    def _back_up(self, p: Point, ids: list[int], target: float) -> None:
        idx = self._features(p, ids)
        now = self._value(p, idx)
        step = self.learner.alpha / self.learner.tilings
        for i in idx:
            self.w[i] += step * (target - now)

    # --- the step protocol -------------------------------------------------------------------------------------

    def act(self, obs: StateObservation) -> Component:
        if obs.step == 0:
            self._states, self._rewards, self._chosen, self._durations = [], [], [], []
        else:
            self._rewards.append(obs.reward)
        self._states.append(obs.state)  # type: ignore[arg-type]
        c, joints, q = self._at = self._joints(obs.state)  # type: ignore[arg-type]
        slot = self._choose(self._expected(c, joints, q), False)
        return self.pushes[self.sets[c][self.agent][slot]]

    def learn(self, joint: JointAction) -> list[Discovery]:
        """The team's joint action at the last state: count the others' pushes, back the decision before it up
        toward it, and test the window that ended there."""
        assert self._at is not None
        c, joints, q = self._at
        slots = [self.sets[c][k].index(self.pushes.index((int(a), int(b)))) for k, (a, b) in enumerate(joint)]
        j = next(index for index, (js, _) in enumerate(joints) if js == slots)
        ids = joints[j][1]
        self._chosen.append(ids)
        d = self._vector(ids)
        self._durations.append(math.sqrt(d[0] * d[0] + d[1] * d[1]))
        for k in range(self.n):
            if k != self.agent:
                self.counts[c][k][slots[k]] += 1.0
        if len(self._states) < 2:
            return []
        prev = len(self._states) - 2
        self._back_up(self._states[prev], self._chosen[prev],
                      self._rewards[prev] + self.learner.gamma ** self._durations[prev] * q[j])
        return self._discover(prev, True)

    def finish(self, obs: StateObservation) -> list[Discovery]:
        """At the goal, the last decision's update and its windows' tests; a truncated episode learns no more."""
        if not obs.terminal or obs.step == 0:
            return []
        self._rewards.append(obs.reward)
        self._states.append(obs.state)  # type: ignore[arg-type]
        prev = len(self._states) - 2
        self._back_up(self._states[prev], self._chosen[prev], self._rewards[prev])
        found = self._discover(prev, True)
        if self.learner.test_final_window:
            found += self._discover(prev + 1, False)
        return found

    def greedy_component(self, state: Point) -> Component:
        c, joints, q = self._joints(state)
        return self.pushes[self.sets[c][self.agent][self._choose(self._expected(c, joints, q), True)]]

    # --- discovery ---------------------------------------------------------------------------------------------

    def _push_id(self, push: Push) -> int:
        if push in self.pushes:
            return self.pushes.index(push)
        if len(self.pushes) == PUSH_LIBRARY:
            return -1
        self.pushes.append(push)
        return len(self.pushes) - 1

    def _discover(self, end: int, q3_known: bool) -> list[Discovery]:
        """The window ending at decision ``end`` (team_kernel.py's test, for the team): each agent's new push."""
        learner, task, states, chosen = self.learner, self.task, self._states, self._chosen
        if learner.discovery == "none" or end < 2:
            return []
        s1, s2, s3 = states[end - 2], states[end - 1], states[end]
        d = (s3[0] - s1[0], s3[1] - s1[1])
        if point_key(*d) == 0:
            return []
        combined = []
        for i in range(self.n):
            push = combine(self.pushes[chosen[end - 2][i]], self.pushes[chosen[end - 1][i]])
            if push is None:
                return []
            pid = self._push_id(push)
            if pid < 0:
                self.dropped += 1
                return []
            combined.append(pid)
        sx, sy = self._vector(combined)
        if (sx - d[0]) ** 2 + (sy - d[1]) ** 2 >= (SAME_ACTION * task.step_length) ** 2:
            return []
        if not math.isfinite(self.cost(s1, s3)):
            return []
        c1 = self.regions.region(s1)
        sets = self._sets(c1)
        if all(combined[i] in sets[i] for i in range(self.n)):
            return []
        c13 = math.sqrt(d[0] * d[0] + d[1] * d[1])
        if learner.discovery == "potential" and not passes_potential_test(
                learner.gamma, learner.delta, c13, potential(s3, task.goal),
                math.sqrt((s2[0] - s1[0]) ** 2 + (s2[1] - s1[1]) ** 2), potential(s2, task.goal)):
            return []
        found = [Discovery(self.agent, 0, 0, s1, tuple(self.pushes[i] for i in combined))]  # type: ignore[arg-type]
        for i in range(self.n):
            if combined[i] in sets[i]:
                continue
            if len(sets[i]) == PUSH_SLOTS:
                self.dropped += 1
                return found
            sets[i].append(combined[i])
            self.counts[c1][i].append(1.0)
        if learner.approximator == "per-action":
            idx = self._features(s1, combined)
            q3 = self._value(s3, self._features(s3, chosen[end])) if q3_known else 0.0
            target = discovered_value(self._rewards[end - 2], self._rewards[end - 1], learner.gamma, c13, q3)
            now = self._value(s1, idx)
            for i in idx:
                self.w[i] += (target - now) / learner.tilings
        return found


def team_run(plane: Plane, learner: LearnerConfig, max_decisions: int,
             seeds: Sequence[np.random.SeedSequence]) -> tuple[PlaneTeamEnvironment, list[PlaneJal]]:
    """The box's environment and the team of one run, agent i on stream i (rng.agent_seeds of the run's seed)."""
    task = plane_task(plane, TEAM_TASK, len(seeds))
    env = PlaneTeamEnvironment(plane, task, max_decisions, learner.action_scope == "everywhere")
    return env, [PlaneJal(task, i, learner, env.oracle, RandomStream(s)) for i, s in enumerate(seeds)]


class ReadableTeam(ProtocolRun):
    """One run of JAL / JAL-AD by ``len(seeds)`` agents pushing a box on ``plane``, readable (team_kernel.py says the
    algorithm)."""

    def __init__(self, plane: Plane, learner: LearnerConfig, max_decisions: int, seeds: list[np.random.SeedSequence],
                 episodes: int = 0, greedy_every: int = 0) -> None:
        env, agents = team_run(plane, learner, max_decisions, seeds)
        super().__init__(env, agents, episodes, greedy_every)
