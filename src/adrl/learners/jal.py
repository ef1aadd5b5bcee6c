"""Joint Action Learners with action discovery (JAL-AD), and Sarsa-AD as its one-agent case.

One class serves every paper variant: a single-agent task makes it Sarsa /
All-actions / Sarsa-AD (the joint action is the agent's own action and the
model of the others is empty); a multi-agent task makes it JAL / JAL-AD
(Claus & Boutilier 1998). The agent knows only what arrives as observations
(states, rewards, joint actions, relayed discoveries) plus the task and the
cost oracle; it never reads another agent's memory.

Step protocol (the same in-process and over ROS):
    act(obs)      -> own component at obs.state (after applying relayed discoveries)
    learn(joint)  -> Sarsa update of the previous step with Q(s, joint), then the
                     discovery test on the last three states; returns discoveries
    finish(obs)   -> terminal update at the episode's end (and the optional final
                     window test); returns discoveries
    apply(d)      -> add a discovered joint action to the tables (idempotent)
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..geometry import State
from ..maps import potential
from ..rng import RandomStream
from ..worlds.action_sets import ActionSets
from ..worlds.discovery import discover_joint, discovered_value, success_rate
from ..worlds.environment import Discovery, StateObservation
from ..worlds.tasks import Component, Displacement, JointAction, Task, duration, taken_duration
from .config import LearnerConfig
from .joint_table import JointTable

CostFn = Callable[[State, State], float]


class JointActionLearner:
    """Sarsa(0) over joint actions with per-state action sets that discovery grows."""

    def __init__(
        self, task: Task, agent: int, config: LearnerConfig, cost: CostFn, rng: RandomStream
    ) -> None:
        self.task = task
        self.agent = agent
        self.config = config
        self.cost = cost
        self.rng = rng
        self.sets = ActionSets(task)
        self.q: dict[State, JointTable] = {}
        self.counts: dict[State, list[dict[Component, int]]] = {}
        self._others = [j for j in range(task.num_agents) if j != agent]
        self.outcomes: dict[Displacement, list[int]] = {}
        """Per displacement, [tries, successes] (LearnerConfig.success_weighted): a decision succeeds when it
        ends at its intended end."""
        self._reset_trajectory()

    # --- the step protocol ---------------------------------------------------------

    def act(self, obs: StateObservation) -> Component:
        """Choose this agent's component at obs.state, epsilon-greedy on expected value."""
        self._take(obs)
        own = self.sets.get(obs.state)[self.agent]
        if self.rng.uniform() < self.config.epsilon:
            return own[self.rng.index(len(own))]
        values = self.expected_values(obs.state)
        best = max(values)
        ties = [c for c, v in zip(own, values, strict=False) if v == best]
        return ties[0] if len(ties) == 1 else ties[self.rng.index(len(ties))]

    def learn(self, joint: JointAction) -> list[Discovery]:
        """Back up the previous step with Q(s, joint); then test the window (s1, s2, s3)."""
        state = self._states[-1]
        if not self.sets.has_joint(state, joint):
            # another agent used a component it discovered this very step (its relay comes with
            # the next state): what an agent is seen doing is part of its action set
            self._grow(state, joint, value=None)
        self._joints.append(joint)
        for other in self._others:
            self.counts[state][other][joint[other]] += 1
        if len(self._joints) >= 2:
            prev_state, prev_joint = self._states[-2], self._joints[-2]
            self._count(prev_state, prev_joint, state)
            target = self._rewards[-1] + self._discount(prev_state, prev_joint, state) * self.q[state][joint]
            self._update(prev_state, prev_joint, target)
        return self._test_window(offset=1)

    def finish(self, obs: StateObservation) -> list[Discovery]:
        """End of episode: terminal update (none on truncation) and the last window tests."""
        self._take(obs)
        found: list[Discovery] = []
        if self._joints:
            self._count(self._states[-2], self._joints[-1], self._states[-1])
        if obs.terminal and self._joints:
            self._update(self._states[-2], self._joints[-1], self._rewards[-1])
            found = self._test_window(offset=1)
            if self.config.test_final_window:
                found += self._test_window(offset=0)
        self._reset_trajectory()
        return found

    def apply(self, discovery: Discovery) -> None:
        """Add a relayed discovery to this agent's tables (no-op if already known)."""
        self._grow(discovery.state, discovery.joint, value=None)

    # --- values ----------------------------------------------------------------------

    def expected_values(self, state: State) -> list[float]:
        """sum_{a_-i} Q(s, a_i, a_-i) P(a_-i | s) for each own component a_i."""
        self._ensure(state)
        table = self.q[state]
        if not self._others:
            return table.values.tolist()  # type: ignore[no-any-return]
        sets = self.sets.get(state)
        marginals = []
        for other in self._others:
            counts = self.counts[state][other]
            weights = np.array([counts[c] for c in sets[other]], dtype=float)
            marginals.append(weights / weights.sum())
        return table.expected_values(self.agent, marginals)

    def initial_value(self, state: State, joint: JointAction) -> float:
        """Q0 from Phi (docs/design.md, "Q initialisation")."""
        goal = self.task.goal
        if self.config.q_init == "state":
            return potential(state, goal)
        outcome = self.intended_end(state, joint)
        if outcome == goal:
            return 1.0
        return self.config.gamma ** duration(self.task.displacement(joint)) * potential(outcome, goal)

    def intended_end(self, state: State, joint: JointAction) -> State:
        """Where ``joint`` at ``state`` leads without a slip (the cost oracle's word): the target, or ``state``
        when the move is blocked or moves nothing."""
        dx, dy = self.task.displacement(joint)
        target = (state[0] + dx, state[1] + dy)
        return target if (dx, dy) != (0, 0) and math.isfinite(self.cost(state, target)) else state

    def greedy_component(self, state: State) -> Component:
        """The own component of highest expected value (first on ties): the learned policy."""
        own = self.sets.get(state)[self.agent]
        values = self.expected_values(state)
        return own[values.index(max(values))]

    # --- internals --------------------------------------------------------------------

    def _reset_trajectory(self) -> None:
        self._states: list[State] = []
        self._rewards: list[float] = []
        self._joints: list[JointAction] = []

    def _take(self, obs: StateObservation) -> None:
        for discovery in obs.discoveries:
            self.apply(discovery)
        if self._states:
            self._rewards.append(obs.reward)
        self._states.append(obs.state)
        self._episode, self._step = obs.episode, obs.step
        if obs.state != self.task.goal:
            self._ensure(obs.state)

    def _ensure(self, state: State) -> None:
        if state in self.q:
            return
        sets = self.sets.get(state)
        self.q[state] = JointTable(sets, lambda joint: self.initial_value(state, joint))
        self.counts[state] = [{c: 1 for c in own} for own in sets]

    def _discount(self, start: State, joint: JointAction, reached: State) -> float:
        """SMDP: gamma to the duration the decision took (``taken_duration``: its nominal one without noise)."""
        return self.config.gamma ** taken_duration(start, reached, self.task.displacement(joint))

    def _count(self, start: State, joint: JointAction, reached: State) -> None:
        """Count one decision's outcome for the success-weighted potential test (no cost asked otherwise)."""
        displacement = self.task.displacement(joint)
        if self.config.success_weighted and self._within_extent(displacement):
            tally = self.outcomes.setdefault(displacement, [0, 0])
            tally[0] += 1
            tally[1] += reached == self.intended_end(start, joint)

    def _within_extent(self, displacement: Displacement) -> bool:
        """Rates are kept for displacements within the map's extent: beyond it a move is blocked from every
        state (taken at rate 1, as the compiled learners' bounded table does)."""
        extent = self.task.extent
        return extent is None or (abs(displacement[0]) <= extent[0] and abs(displacement[1]) <= extent[1])

    def _success(self, displacement: Displacement) -> float:
        tally = self.outcomes.get(displacement)
        return 1.0 if tally is None else success_rate(tally[0], tally[1])

    def _update(self, state: State, joint: JointAction, target: float) -> None:
        table = self.q[state]
        table[joint] += self.config.alpha * (target - table[joint])

    def _q(self, state: State, joint: JointAction) -> float:
        return 0.0 if state == self.task.goal else self.q[state][joint]

    def _test_window(self, offset: int) -> list[Discovery]:
        """Lines 16-18 on the window whose third state is ``offset`` steps before the latest."""
        end = len(self._states) - 1 - offset
        if end < 2:
            return []
        s1, s2, s3 = self._states[end - 2 : end + 1]
        joints = (self._joints[end - 2], self._joints[end - 1])
        if self.config.window_states == "intended":
            s2 = self.intended_end(s1, joints[0])
            s3 = self.intended_end(s2, joints[1])
        found = discover_joint(self.task, self.sets, self.cost, self.config.discovery, self.config.gamma,
                               self.config.delta, (s1, s2, s3), joints,
                               self._success if self.config.success_weighted else None)
        if found is None:
            return []
        joint, cost_13 = found
        q_3 = self._q(self._states[end], self._joints[end]) if end < len(self._joints) else 0.0  # as observed
        value = discovered_value(self._rewards[end - 2], self._rewards[end - 1], self.config.gamma, cost_13, q_3)
        self._grow(s1, joint, value)
        return [Discovery(self.agent, self._episode, self._step, s1, joint)]

    def _grow(self, state: State, joint: JointAction, value: float | None) -> None:
        """Append the joint action's components to the sets at state; new joint cells get Q0."""
        self._ensure(state)
        grown = self.sets.add(state, joint)
        if not grown:
            return
        table = self.q[state]
        table.grow(self.sets.get(state), lambda cell: self.initial_value(state, cell))
        for agent in grown:
            if agent != self.agent:
                self.counts[state][agent][joint[agent]] = 1
        if value is not None:
            table[joint] = value
