"""The in-process step loop: the same protocol the ROS nodes speak, without transport."""

from __future__ import annotations

from typing import Callable, Protocol, Sequence

from ..worlds.environment import Discovery, EpisodeMetrics, Environment, StateObservation
from ..worlds.tasks import Component, JointAction


class Agent(Protocol):
    """The small interface an agent node hosts (see learners.jal for the protocol)."""

    def act(self, obs: StateObservation) -> Component: ...

    def learn(self, joint: JointAction) -> list[Discovery]: ...

    def finish(self, obs: StateObservation) -> list[Discovery]: ...


def run_episode(env: Environment, agents: Sequence[Agent]) -> EpisodeMetrics:
    """One episode: state -> components -> joint action -> learning -> step."""
    obs = env.reset()
    while not (obs.terminal or obs.truncated):
        joint = tuple(agent.act(obs) for agent in agents)
        for agent in agents:
            env.report(agent.learn(joint))
        obs = env.step(joint)
    for agent in agents:
        env.report(agent.finish(obs))
    return env.end_episode()


def run_episodes(
    env: Environment, agents: Sequence[Agent], episodes: int,
    progress: Callable[[int], None] | None = None,
) -> list[EpisodeMetrics]:
    results = []
    for _ in range(episodes):
        results.append(run_episode(env, agents))
        if progress is not None:
            progress(1)
    return results
