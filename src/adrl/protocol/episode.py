"""The in-process step loop: the same protocol the ROS nodes speak, without transport."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

from ..geometry import State
from ..worlds.environment import Discovery, Environment, EpisodeMetrics, StateObservation
from ..worlds.tasks import Component, JointAction
from .agent_side import AgentSide
from .env_side import EnvProtocol
from .events import Event
from .learner import Learner


class EpisodeTap(Protocol):
    """Sees what the distributed runtime would publish (for recording in-process runs)."""

    def state(self, obs: StateObservation, previous: JointAction | None) -> None: ...

    def answer(self, agent: int, obs: StateObservation, component: Component | None,
               found: list[Discovery]) -> None: ...

    def transition(self, before: StateObservation, joint: JointAction, after: StateObservation,
                   distance: float, intended: State) -> None: ...

    def episode(self, metrics: EpisodeMetrics) -> None: ...


def run_episode(env: Environment, agents: Sequence[Learner], tap: EpisodeTap | None = None,
                agent_ids: Sequence[str] | None = None, greedy: bool = False,
                events: dict[str, list[Event]] | None = None) -> EpisodeMetrics:
    """One episode through both sides of the step protocol (adrl/protocol/env_side.py, agent_side.py), as
    the ROS runtime drives them, without transport.

    Each agent's side first learns from the previous joint action, then chooses (or, at
    the episode's end, makes its final update), and its answer goes to the
    environment's side, which checks it and grants its discoveries exactly as it does for a
    message; once every agent has answered, the joint action is executed and the
    discoveries are relayed with the next state. An answer either side refuses
    is a disagreement between a learner and the environment: ProtocolError.
    With ``greedy``, the episode's greedy rollout follows (adrl/worlds/greedy.py): each
    agent answers its states with ``greedy_component`` and learns nothing. ``events``: each
    side's ordered events (``env``, ``agent-<id>``: the nodes' roles, adrl/protocol/events.py).
    """
    ids = tuple(agent_ids) if agent_ids is not None else tuple(str(i) for i in range(len(agents)))
    protocol = EnvProtocol(env, ids, episodes=env.episode + 2,  # exactly one more episode of this env
                           evaluate=lambda episode: greedy, events=_events(events, "env"))
    obs: StateObservation | None = protocol.start()
    assert obs is not None
    sides = [AgentSide(agent, i, env.task, obs.episode + 1, lambda episode: greedy, obs.episode,
                       _events(events, f"agent-{ids[i]}")) for i, agent in enumerate(agents)]
    joint: JointAction | None = None
    while obs is not None:
        if tap is not None:
            tap.state(obs, joint)
        result = None
        for index, (agent_id, side) in enumerate(zip(ids, sides, strict=False)):
            answer = side.offer(obs, joint)
            assert answer is not None, "in-process, no state comes twice"
            component, found = answer.component, answer.found
            if tap is not None:
                tap.answer(index, obs, component, found)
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
            assert obs is not None and result.before is not None and result.intended is not None
            tap.transition(result.before, joint, obs, result.distance, result.intended)
    raise AssertionError("the protocol ended without closing the episode")


def _events(events: dict[str, list[Event]] | None, role: str) -> list[Event] | None:
    return None if events is None else events.setdefault(role, [])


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
