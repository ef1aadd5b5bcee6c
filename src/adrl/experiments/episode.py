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


class EpisodeTap(Protocol):
    """Sees what the distributed runtime would publish (for recording in-process runs)."""

    def state(self, obs: StateObservation, previous: JointAction | None) -> None: ...

    def answer(self, agent: int, obs: StateObservation, component: Component | None,
               found: list[Discovery]) -> None: ...

    def transition(self, before: StateObservation, joint: JointAction, after: StateObservation,
                   distance: float) -> None: ...

    def episode(self, metrics: EpisodeMetrics) -> None: ...


def run_episode(env: Environment, agents: Sequence[Agent], tap: EpisodeTap | None = None) -> EpisodeMetrics:
    """One episode, in exactly the order of the ROS step protocol (adrl.runtime.env_protocol).

    Each agent first learns from the previous joint action, then chooses (or, at
    the episode's end, makes its final update); its discoveries are reported
    before the joint action is executed and relayed with the next state.
    """
    obs = env.reset()
    joint: JointAction | None = None
    while True:
        if tap is not None:
            tap.state(obs, joint)
        ended = obs.terminal or obs.truncated
        components = []
        for index, agent in enumerate(agents):
            found = agent.learn(joint) if joint is not None else []
            if ended:
                found += agent.finish(obs)
            else:
                components.append(agent.act(obs))
            if tap is not None:
                tap.answer(index, obs, None if ended else components[-1], found)
            env.report(found)
        if ended:
            metrics = env.end_episode()
            if tap is not None:
                tap.episode(metrics)
            return metrics
        joint = tuple(components)
        before, obs = obs, env.step(joint)
        if tap is not None:
            tap.transition(before, joint, obs, env.last_distance)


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
