"""Independent Sarsa: each agent learns Q over its own component only (no model of the others).

The classic independent-learner baseline of Claus & Boutilier (1998): the other
agents are part of the environment. It does not run the discovery test itself,
but it applies every relayed discovery (its own component of it), so it can
join a JAL-AD team.
"""

from __future__ import annotations

from ..geometry import State
from ..maps import potential
from ..rng import RandomStream
from ..worlds.action_sets import ActionSets
from ..worlds.environment import Discovery, StateObservation
from ..worlds.tasks import Component, Displacement, JointAction, Task, taken_duration
from .config import LearnerConfig
from .jal import CostFn


class IndependentSarsa:
    """Sarsa(0) on (state, own component), SMDP-discounted by the joint move's length."""

    def __init__(self, task: Task, agent: int, config: LearnerConfig, cost: CostFn, rng: RandomStream) -> None:
        self.task, self.agent, self.config, self.rng = task, agent, config, rng
        self.sets = ActionSets(task)
        self.q: dict[State, dict[Component, float]] = {}
        self._previous: tuple[State, Component, Displacement] | None = None
        """The last decision: its state, this agent's component and the joint displacement."""
        self._reward = 0.0
        self._state: State | None = None

    def act(self, obs: StateObservation) -> Component:
        self._observe(obs)
        own = self.sets.get(obs.state)[self.agent]
        table = self._table(obs.state)
        if self.rng.uniform() < self.config.epsilon:
            return own[self.rng.index(len(own))]
        best = max(table[c] for c in own)
        ties = [c for c in own if table[c] == best]
        return ties[0] if len(ties) == 1 else ties[self.rng.index(len(ties))]

    def learn(self, joint: JointAction) -> list[Discovery]:
        assert self._state is not None
        component = joint[self.agent]
        if self._previous is not None:
            state, prev_component, displacement = self._previous
            discount = self.config.gamma ** taken_duration(state, self._state, displacement)  # SMDP, as it went
            self._update(state, prev_component, self._reward + discount * self._table(self._state)[component])
        self._previous = (self._state, component, self.task.displacement(joint))
        return []

    def finish(self, obs: StateObservation) -> list[Discovery]:
        self._observe(obs)
        if obs.terminal and self._previous is not None:
            state, component, _ = self._previous
            self._update(state, component, self._reward)
        self._previous, self._state = None, None
        return []

    def apply(self, discovery: Discovery) -> None:
        component = discovery.joint[self.agent]
        own = self.sets.get(discovery.state)[self.agent]
        if component not in own:
            joint = tuple(component if i == self.agent else self.sets.get(discovery.state)[i][0]
                          for i in range(self.task.num_agents))
            self.sets.add(discovery.state, joint)
            self._table(discovery.state)[component] = potential(discovery.state, self.task.goal)

    def greedy_component(self, state: State) -> Component:
        table = self._table(state)
        own = self.sets.get(state)[self.agent]
        return max(own, key=table.__getitem__)

    def _observe(self, obs: StateObservation) -> None:
        for discovery in obs.discoveries:
            self.apply(discovery)
        self._reward = obs.reward
        self._state = obs.state

    def _table(self, state: State) -> dict[Component, float]:
        table = self.q.get(state)
        if table is None:
            phi = 0.0 if state == self.task.goal else potential(state, self.task.goal)
            table = {c: phi for c in self.sets.get(state)[self.agent]}
            self.q[state] = table
        return table

    def _update(self, state: State, component: Component, target: float) -> None:
        table = self._table(state)
        table[component] += self.config.alpha * (target - table[component])
