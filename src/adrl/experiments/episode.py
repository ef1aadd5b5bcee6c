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
    """One episode, in exactly the order of the ROS step protocol (adrl.runtime.env_protocol).

    Each agent first learns from the previous joint action, then chooses (or, at
    the episode's end, makes its final update); its discoveries are reported
    before the joint action is executed and relayed with the next state.
    """
    obs = env.reset()
    joint: JointAction | None = None
    while True:
        ended = obs.terminal or obs.truncated
        components = []
        for agent in agents:
            found = agent.learn(joint) if joint is not None else []
            if ended:
                found += agent.finish(obs)
            else:
                components.append(agent.act(obs))
            env.report(found)
        if ended:
            return env.end_episode()
        joint = tuple(components)
        obs = env.step(joint)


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
