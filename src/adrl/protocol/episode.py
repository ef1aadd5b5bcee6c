"""The in-process step loop: the same protocol the ROS nodes speak, without transport."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

from ..worlds.environment import Discovery, Environment, EpisodeMetrics, StateObservation
from ..worlds.tasks import Component, JointAction
from .env_side import EnvProtocol
from .learner import Learner


class EpisodeTap(Protocol):
    """Sees what the distributed runtime would publish (for recording in-process runs)."""

    def state(self, obs: StateObservation, previous: JointAction | None) -> None: ...

    def answer(self, agent: int, obs: StateObservation, component: Component | None,
               found: list[Discovery]) -> None: ...

    def transition(self, before: StateObservation, joint: JointAction, after: StateObservation,
                   distance: float) -> None: ...

    def episode(self, metrics: EpisodeMetrics) -> None: ...


def run_episode(env: Environment, agents: Sequence[Learner], tap: EpisodeTap | None = None,
                agent_ids: Sequence[str] | None = None, greedy: bool = False) -> EpisodeMetrics:
    """One episode through the environment's step protocol (adrl/protocol/env_side.py), as the ROS
    runtime drives it, without transport.

    Each agent first learns from the previous joint action, then chooses (or, at
    the episode's end, makes its final update), and its answer goes to the
    protocol, which checks it and grants its discoveries exactly as it does for a
    message; once every agent has answered, the joint action is executed and the
    discoveries are relayed with the next state. An answer the protocol refuses
    is a disagreement between a learner and the environment: ProtocolError.
    With ``greedy``, the episode's greedy rollout follows (adrl/worlds/greedy.py): each
    agent answers its states with ``greedy_component`` and learns nothing.
    """
    ids = tuple(agent_ids) if agent_ids is not None else tuple(str(i) for i in range(len(agents)))
    protocol = EnvProtocol(env, ids, episodes=env.episode + 2,  # exactly one more episode of this env
                           evaluate=lambda episode: greedy)
    obs: StateObservation | None = protocol.start()
    joint: JointAction | None = None
    while obs is not None:
        if tap is not None:
            tap.state(obs, joint)
        ended = obs.terminal or obs.truncated
        result = None
        for agent_id, agent in zip(ids, agents, strict=False):
            found, component = [], None
            if obs.greedy:
                component = None if ended else agent.greedy_component(obs.state)
            elif ended:
                found = (agent.learn(joint) if joint is not None else []) + agent.finish(obs)
            else:
                found = agent.learn(joint) if joint is not None else []
                component = agent.act(obs)
            if tap is not None:
                tap.answer(ids.index(agent_id), obs, component, found)
            result = protocol.offer(agent_id, obs.episode, obs.step, component or (), [
                (d.state, [v for c in d.joint for v in c], len(d.joint[0])) for d in found])
            dropped = protocol.take_dropped()
            if dropped:
                raise dropped[0]
        assert result is not None
        if result.finished is not None:
            if tap is not None:
                tap.episode(result.finished)
            return result.finished
        obs, joint = result.observation, result.joint
        if tap is not None and joint is not None:
            assert obs is not None and result.before is not None
            tap.transition(result.before, joint, obs, result.distance)
    raise AssertionError("the protocol ended without closing the episode")


def run_episodes(
    env: Environment, agents: Sequence[Learner], episodes: int,
    progress: Callable[[int], None] | None = None,
) -> list[EpisodeMetrics]:
    results = []
    for _ in range(episodes):
        results.append(run_episode(env, agents))
        if progress is not None:
            progress(1)
    return results
