"""A learner that only observes: for watching live runs or replayed logs without taking part.

It keeps the trajectory it is shown and the discoveries relayed to it, so a
user can inspect what a run did; it never chooses an action.
"""

from __future__ import annotations

from ..errors import ProtocolError
from ..geometry import State
from ..rng import RandomStream
from ..worlds.environment import Discovery, StateObservation
from ..worlds.tasks import Component, JointAction, Task
from .config import LearnerConfig
from .jal import CostFn

OBSERVER = "observer"


class Observer:
    """Counts states, joint actions, discoveries and episodes; acts never."""

    observes_only = True

    def __init__(self, task: Task, agent: int, config: LearnerConfig, cost: CostFn, rng: RandomStream) -> None:
        self.task = task
        self.visits: dict[State, int] = {}
        self.joint_actions = 0
        self.discoveries: list[Discovery] = []
        self.episodes = 0

    def act(self, obs: StateObservation) -> Component:
        raise ProtocolError("the observer learner never acts; run it outside the team (observe mode)")

    def observe(self, obs: StateObservation) -> None:
        self.visits[obs.state] = self.visits.get(obs.state, 0) + 1
        self.discoveries.extend(obs.discoveries)
        if obs.terminal or obs.truncated:
            self.episodes += 1

    def learn(self, joint: JointAction) -> list[Discovery]:
        self.joint_actions += 1
        return []

    def finish(self, obs: StateObservation) -> list[Discovery]:
        self.observe(obs)
        return []

    def apply(self, discovery: Discovery) -> None:
        self.discoveries.append(discovery)
