"""The per-step messages as raw CDR bytes, coded by rosbags instead of rclpy's message classes.

rclpy builds a received message out of Python objects through the generated
classes' property setters: ~20 us for one StepState here, more than the learner's
own work for that step. rosbags compiles a codec per type (~5 us each way), so the
environment and agent nodes subscribe raw to the lockstep topics and code
StepState and ActionComponent with it, and the environment its per-step Transition
record (benchmarks/bench_distributed.py). The bytes on the wire are the same CDR as
rclpy's; the per-episode and rarer messages keep rclpy's classes.

Decoding is where untrusted bytes meet the node: anything rosbags cannot decode
(truncated, a forged length field) becomes a ProtocolError naming the type.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from adrl.errors import ProtocolError
from adrl.logs.msgdefs import msg_text
from adrl.worlds.environment import Discovery, StateObservation
from adrl.worlds.tasks import JointAction

from .convert import flatten, to_state, unflatten

STATE_TYPE = "adrl_interfaces/msg/StepState"
ANSWER_TYPE = "adrl_interfaces/msg/ActionComponent"
TRANSITION_TYPE = "adrl_interfaces/msg/Transition"
_ADRL_TYPES = ("DiscoveredAction", "StepState", "ActionComponent", "Transition")


def _int32(values: Sequence[int]) -> np.ndarray:
    return np.array(values, dtype=np.int32)


class Wire:
    """Encoder and decoder of the per-step CDR bytes; header stamps are wall-clock time."""

    def __init__(self) -> None:
        self.store = get_typestore(Stores.ROS2_JAZZY)
        types: dict[str, Any] = {}
        for name in _ADRL_TYPES:
            types.update(get_types_from_msg(msg_text("adrl_interfaces", name), f"adrl_interfaces/msg/{name}"))
        self.store.register(types)
        self._state = self.store.types[STATE_TYPE]
        self._answer = self.store.types[ANSWER_TYPE]
        self._transition = self.store.types[TRANSITION_TYPE]
        self._discovery = self.store.types["adrl_interfaces/msg/DiscoveredAction"]
        self._header = self.store.types["std_msgs/msg/Header"]
        self._time = self.store.types["builtin_interfaces/msg/Time"]

    # --- encoding --------------------------------------------------------------------

    def state(self, obs: StateObservation, previous: JointAction | None, agent_ids: Sequence[str]) -> bytes:
        if not np.isfinite(obs.reward):
            raise ProtocolError(f"reward {obs.reward} is not finite")
        flat, length = flatten(previous) if previous else ([], 0)
        msg = self._state(
            header=self._stamp(), episode=obs.episode, step=obs.step, state=_int32(obs.state),
            reward=float(obs.reward), terminal=obs.terminal, truncated=obs.truncated, joint_action=_int32(flat),
            component_length=length, discoveries=[self._discovery_msg(d, agent_ids) for d in obs.discoveries],
        )
        return bytes(self.store.serialize_cdr(msg, STATE_TYPE))

    def answer(self, agent_id: str, obs: StateObservation, component: Sequence[int] | None,
               found: Sequence[Discovery], agent_ids: Sequence[str]) -> bytes:
        msg = self._answer(
            header=self._stamp(), agent_id=agent_id, episode=obs.episode, step=obs.step,
            action=_int32(component if component is not None else []),
            discoveries=[self._discovery_msg(d, agent_ids) for d in found],
        )
        return bytes(self.store.serialize_cdr(msg, ANSWER_TYPE))

    def transition(self, before: StateObservation, joint: JointAction, after: StateObservation,
                   distance: float) -> bytes:
        flat, length = flatten(joint)
        msg = self._transition(
            header=self._stamp(), episode=before.episode, step=before.step, state=_int32(before.state),
            joint_action=_int32(flat), component_length=length, reward=float(after.reward),
            next_state=_int32(after.state), terminal=after.terminal, distance=float(distance),
        )
        return bytes(self.store.serialize_cdr(msg, TRANSITION_TYPE))

    # --- decoding --------------------------------------------------------------------

    def decode(self, raw: bytes, type_name: str) -> Any:
        """The message in ``raw``; ProtocolError for bytes that are not a valid ``type_name``."""
        try:
            return self.store.deserialize_cdr(raw, type_name)
        except Exception as err:  # rosbags raises struct, index and value errors alike
            raise ProtocolError(f"{len(raw)} bytes that are not a valid {type_name} ({type(err).__name__}: {err})"
                                ) from None

    def observation(self, raw: bytes, agent_ids: Sequence[str],
                    num_agents: int) -> tuple[StateObservation, JointAction | None]:
        """The observation and the previous joint action (None at step 0) of StepState bytes."""
        msg = self.decode(raw, STATE_TYPE)
        if not np.isfinite(msg.reward):
            raise ProtocolError(f"reward {msg.reward} is not finite")
        previous = None
        if msg.step > 0:
            previous = unflatten(msg.joint_action.tolist(), msg.component_length, num_agents)
        elif len(msg.joint_action):
            raise ProtocolError("step 0 carries no previous joint action")
        discoveries = tuple(
            Discovery(agent_ids.index(d.agent_id) if d.agent_id in agent_ids else -1, d.episode, d.step,
                      to_state(d.state.tolist()), unflatten(d.joint_action.tolist(), d.component_length, num_agents))
            for d in msg.discoveries
        )
        obs = StateObservation(msg.episode, msg.step, to_state(msg.state.tolist()), float(msg.reward),
                               bool(msg.terminal), bool(msg.truncated), discoveries)
        return obs, previous

    # --- internals -------------------------------------------------------------------

    def _discovery_msg(self, d: Discovery, agent_ids: Sequence[str]) -> Any:
        flat, length = flatten(d.joint)
        agent = agent_ids[d.agent] if 0 <= d.agent < len(agent_ids) else ""
        return self._discovery(agent_id=agent, episode=d.episode, step=d.step, state=_int32(d.state),
                               joint_action=_int32(flat), component_length=length)

    def _stamp(self) -> Any:
        sec, nanosec = divmod(time.time_ns(), 1_000_000_000)
        return self._header(stamp=self._time(sec=sec, nanosec=nanosec), frame_id="")
