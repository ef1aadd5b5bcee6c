"""What the environment's side of a step asks of a learner: the one Protocol every runtime drives (the
in-process loop, the compiled kernels' twin, the agent node), and the shape an answer must have.

docs/agent-contract.md explains it in prose; ``adrl.learners.contract.check_learner`` tries a class
against it.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from ..errors import ConfigError
from ..geometry import State
from ..worlds.environment import Discovery, StateObservation
from ..worlds.tasks import Component, JointAction

__all__ = ["LEARNER_METHODS", "Learner", "as_component"]

LEARNER_METHODS = ("act", "learn", "finish", "greedy_component")
"""What the environment's side of a step calls (``greedy_component`` in greedy rollouts, docs/design.md "The
greedy path"); ``apply`` (relayed discoveries) is the learner's own business."""


@runtime_checkable
class Learner(Protocol):
    """Built as ``cls(task, agent_index, config, cost, rng)``; then, per step of every episode:

    ``learn(joint)`` the previous joint action (from step 1 on) -> discoveries;
    ``act(obs)`` -> this agent's component at ``obs.state`` (one of its set there, or of its
    discoveries in this answer), or at the episode's end ``finish(obs)`` -> discoveries.
    In a greedy rollout (after some episodes): ``greedy_component(state)`` -> the learned policy's
    component at ``state``, one of its set there, without drawing from its random stream or learning.
    """

    def act(self, obs: StateObservation) -> Component: ...

    def learn(self, joint: JointAction) -> list[Discovery]: ...

    def finish(self, obs: StateObservation) -> list[Discovery]: ...

    def greedy_component(self, state: State) -> Component: ...


def as_component(value: Any) -> tuple[int, ...]:
    """An action as the protocol takes it: a tuple of ints (ConfigError naming what came instead)."""
    if isinstance(value, tuple) and all(isinstance(v, int) and not isinstance(v, bool) for v in value):
        return value
    raise ConfigError(f"an action is a tuple of ints, got {value!r} ({type(value).__name__})")
