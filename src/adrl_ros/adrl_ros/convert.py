"""Message <-> core record conversions, with the checks untrusted input needs.

The per-step messages (StepState, ActionComponent, Transition) are coded in ``wire``.
"""

from __future__ import annotations

from typing import Sequence

from adrl_interfaces.msg import DiscoveredAction, Discoveries, EpisodeSummary

from adrl.errors import ProtocolError
from adrl.geometry import State
from adrl.worlds.environment import Discovery, EpisodeMetrics
from adrl.worlds.tasks import JointAction


def to_state(values: Sequence[int]) -> State:
    if len(values) != 2:
        raise ProtocolError(f"a state has 2 coordinates (x, y), got {len(values)}: {list(values)}")
    return int(values[0]), int(values[1])


def flatten(joint: JointAction) -> tuple[list[int], int]:
    return [v for component in joint for v in component], len(joint[0]) if joint else 0


def unflatten(values: Sequence[int], length: int, num_agents: int) -> JointAction:
    if length < 1 or len(values) != length * num_agents:
        raise ProtocolError(
            f"joint action {list(values)} with component length {length} does not hold {num_agents} components"
        )
    return tuple(tuple(int(v) for v in values[i : i + length]) for i in range(0, len(values), length))


def discovery_msg(d: Discovery, agent_ids: Sequence[str]) -> DiscoveredAction:
    flat, length = flatten(d.joint)
    agent = agent_ids[d.agent] if 0 <= d.agent < len(agent_ids) else ""
    return DiscoveredAction(agent_id=agent, episode=d.episode, step=d.step, state=list(d.state),
                            joint_action=flat, component_length=length)


def discoveries_msg(agent_id: str, episode: int, step: int, found: Sequence[Discovery],
                    agent_ids: Sequence[str]) -> Discoveries:
    return Discoveries(agent_id=agent_id, episode=episode, step=step,
                       actions=[discovery_msg(d, agent_ids) for d in found])


def summary_msg(m: EpisodeMetrics) -> EpisodeSummary:
    return EpisodeSummary(
        episode=m.episode, path_length=float(m.path_length), decisions=m.decisions,
        sample_complexity=m.sample_complexity, new_actions=m.new_actions,
        episode_return=float(m.episode_return), steps=m.steps, truncated=m.truncated,
    )
