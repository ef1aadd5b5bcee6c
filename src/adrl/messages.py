"""Every message adrl publishes or records, built in one place and coded as CDR bytes.

One codec for both runtimes: the environment and agent nodes publish these bytes
(rclpy publishes ``bytes`` as they are) and record them, the in-process recorder
records the same bytes, and the agents decode the per-step messages with it. Each
message's shape is written once, in one function below.

rosbags compiles a codec per type (~5 us each way, ~4x cheaper than building
rclpy's message classes through their property setters), and needs no ROS
runtime, so this module belongs to the core. The bytes are the standard CDR of
the generated types (tested against rclpy's own codec, tests/ros/test_wire.py).
Every header carries the step's time (``begin_step``; adrl/views.py), in frame
``map`` (states are map corners): one clock for a whole run.

Decoding is where untrusted bytes meet a node: anything rosbags cannot decode
(truncated, a forged length field) becomes a ProtocolError naming the type.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from .auth.tags import TAG_LENGTH, sign_answer, sign_state
from .cdr_layouts import (
    CDR_HEADER,
    CLOCK,
    FRAME,
    SUMMARY,
    NotPlain,
    TfLayout,
    plain_answer_struct,
    plain_state_struct,
    read_plain_answer,
    read_plain_state,
    transition_struct,
)
from .errors import ProtocolError
from .geometry import State
from .maps import OBSTACLE, TileMap
from .msgdefs import msg_text
from .names import ACTION_TOPIC, DISCOVERIES_TOPIC, JOINT_ACTION_TOPIC, MAP_FRAME, STATE_TOPIC
from .worlds.environment import Discovery, EpisodeMetrics, StateObservation
from .worlds.tasks import JointAction

STATE_TYPE = "adrl_interfaces/msg/StepState"
ANSWER_TYPE = "adrl_interfaces/msg/ActionComponent"
TRANSITION_TYPE = "adrl_interfaces/msg/Transition"
DISCOVERIES_TYPE = "adrl_interfaces/msg/Discoveries"
PLANE_STATE_TYPE = "adrl_interfaces/msg/PlaneState"
PLANE_ANSWER_TYPE = "adrl_interfaces/msg/PlaneAnswer"
PLANE_TRANSITION_TYPE = "adrl_interfaces/msg/PlaneTransition"
PLANE_DISCOVERIES_TYPE = "adrl_interfaces/msg/PlaneDiscoveries"
_ADRL_TYPES = ("DiscoveredAction", "StepState", "ActionComponent", "Transition", "Discoveries", "EpisodeSummary",
               "PlaneDiscovery", "PlaneState", "PlaneAnswer", "PlaneTransition", "PlaneDiscoveries")


def to_state(values: Sequence[int]) -> State:
    if len(values) != 2:
        raise ProtocolError(f"a state has 2 coordinates (x, y), got {len(values)}: {list(values)}")
    return int(values[0]), int(values[1])


def flatten(joint: JointAction | None) -> tuple[list[int], int]:
    """A joint action as the messages carry it: components concatenated, and their length."""
    if not joint:
        return [], 0
    return [v for component in joint for v in component], len(joint[0])


def unflatten(values: Sequence[float], length: int, num_agents: int, number: type = int) -> JointAction:
    """Components of ``length`` values each, read as ``number`` (int on the tile tasks, float on the planes)."""
    if length < 1 or len(values) != length * num_agents:
        raise ProtocolError(
            f"joint action {list(values)} with component length {length} does not hold {num_agents} components"
        )
    return tuple(tuple(map(number, values[i : i + length])) for i in range(0, len(values), length))


def to_point(values: Sequence[float]) -> tuple[float, float]:
    """A continuous task's state: two finite coordinates (metres)."""
    if len(values) != 2 or not all(math.isfinite(v) for v in values):
        raise ProtocolError(f"a point has 2 finite coordinates (x, y), got {list(values)}")
    return float(values[0]), float(values[1])


def _previous(obs: StateObservation, joint: Sequence[float], length: int, num_agents: int,
              number: type = int) -> JointAction | None:
    """A StepState's previous joint action: from step 1 of an episode on, never in a greedy rollout."""
    if obs.step > 0 and not obs.greedy:
        return unflatten(joint, length, num_agents, number)
    if joint:
        raise ProtocolError(f"{'a greedy rollout' if obs.greedy else 'step 0'} carries no previous joint action")
    return None


class Wire:
    """Encoder and decoder of adrl's messages (one per process: building the codecs takes ~50 ms)."""

    STATE, ANSWER, TRANSITION, DISCOVERIES = STATE_TYPE, ANSWER_TYPE, TRANSITION_TYPE, DISCOVERIES_TYPE
    """The per-step messages' types (a continuous task's are PlaneWire's)."""
    DISCOVERY = "adrl_interfaces/msg/DiscoveredAction"
    PACKED = True
    """The common shapes go through the fixed layouts (cdr_layouts.py); PlaneWire's through the generic codec."""
    number: type = int
    """How states and components read: tile corners and moves are ints."""

    @staticmethod
    def _array(values: Sequence[float]) -> np.ndarray:
        return np.array(values, dtype=np.int32)

    @staticmethod
    def _point(values: Sequence[float]) -> Any:
        return to_state(values)  # type: ignore[arg-type]

    @property
    def topic_types(self) -> dict[str, str]:
        """The per-step topics' types under this codec (adrl.names.RECORDED_TOPICS names the tile tasks')."""
        return {STATE_TOPIC: self.STATE, ACTION_TOPIC: self.ANSWER, JOINT_ACTION_TOPIC: self.TRANSITION,
                DISCOVERIES_TOPIC: self.DISCOVERIES}

    def __init__(self) -> None:
        self.store = get_typestore(Stores.ROS2_JAZZY)
        types: dict[str, Any] = {}
        for name in _ADRL_TYPES:
            types.update(get_types_from_msg(msg_text("adrl_interfaces", name), f"adrl_interfaces/msg/{name}"))
        self.store.register(types)
        self._t = self.store.types
        self._tf_layouts: dict[tuple[tuple[str, str], ...], TfLayout] = {}
        self.stamp_ns = time.time_ns()
        """The time in every header built now: the current step's (wall-clock ns when it began)."""

    def begin_step(self) -> int:
        """A new step's time: now, and never earlier than the last step's (the clock only goes forward)."""
        self.stamp_ns = max(time.time_ns(), self.stamp_ns + 1)
        return self.stamp_ns

    # --- the per-step messages ---------------------------------------------------------

    def state(self, obs: StateObservation, previous: JointAction | None, agent_ids: Sequence[str],
              keys: Sequence[bytes] | None = None) -> bytes:
        """A StepState, with one tag per agent when ``keys`` (their session keys, in agent order) are given."""
        if not math.isfinite(obs.reward):
            raise ProtocolError(f"reward {obs.reward} is not finite")
        flat, length = flatten(previous)
        tag_bytes = TAG_LENGTH * len(keys) if keys is not None else 0
        if self.PACKED and not obs.discoveries:  # packed: the same bytes, a fifth of the time (tests/core/test_views.py)
            raw = plain_state_struct(len(flat), tag_bytes).pack(
                CDR_HEADER, *divmod(self.stamp_ns, 1_000_000_000), len(FRAME), FRAME, obs.episode, obs.step,
                2, *obs.state, float(obs.reward), obs.terminal, obs.truncated, len(flat), *flat, length, 0,
                obs.greedy, tag_bytes, *bytes(tag_bytes))
        else:
            raw = self._encode(self.STATE, header=self._header(), episode=obs.episode, step=obs.step,
                               state=self._array(obs.state), reward=float(obs.reward), terminal=obs.terminal,
                               truncated=obs.truncated, joint_action=self._array(flat), component_length=length,
                               discoveries=[self._discovery(d, agent_ids) for d in obs.discoveries],
                               greedy=obs.greedy, tags=np.zeros(tag_bytes, dtype=np.uint8))
        return sign_state(keys, raw) if keys is not None else raw

    def answer(self, agent_id: str, obs: StateObservation, component: Sequence[int] | None,
               found: Sequence[Discovery], agent_ids: Sequence[str], key: bytes | None = None) -> bytes:
        """An agent's answer, tagged with its session key when the run has keys (adrl/auth/tags.py)."""
        if self.PACKED and not found:  # packed: the generic encoder's bytes (tests/core/test_views.py)
            values = list(component) if component is not None else []
            name = agent_id.encode() + b"\x00"
            tag_bytes = TAG_LENGTH if key is not None else 0
            raw = plain_answer_struct(len(name), len(values), tag_bytes).pack(
                CDR_HEADER, *divmod(self.stamp_ns, 1_000_000_000), len(FRAME), FRAME, len(name), name,
                obs.episode, obs.step, len(values), *values, 0, tag_bytes, *bytes(tag_bytes))
            return sign_answer(key, raw) if key is not None else raw
        raw = self._encode(self.ANSWER, header=self._header(), agent_id=agent_id, episode=obs.episode,
                           step=obs.step, action=self._array(component if component is not None else []),
                           discoveries=[self._discovery(d, agent_ids) for d in found],
                           tag=np.zeros(TAG_LENGTH if key is not None else 0, dtype=np.uint8))
        return sign_answer(key, raw) if key is not None else raw

    def transition(self, before: StateObservation, joint: JointAction, after: StateObservation,
                   distance: float, intended: State) -> bytes:
        flat, length = flatten(joint)
        if not self.PACKED:
            return self._encode(self.TRANSITION, header=self._header(), episode=before.episode, step=before.step,
                                state=self._array(before.state), joint_action=self._array(flat),
                                component_length=length, reward=float(after.reward),
                                next_state=self._array(after.state), terminal=after.terminal,
                                distance=float(distance), intended_state=self._array(intended))
        return transition_struct(len(flat)).pack(  # packed: the generic encoder's bytes (tests/core/test_views.py)
            CDR_HEADER, *divmod(self.stamp_ns, 1_000_000_000), len(FRAME), FRAME, before.episode, before.step,
            2, *before.state, len(flat), *flat, length, float(after.reward), 2, *after.state, after.terminal,
            float(distance), 2, *intended)

    # --- the rarer messages ------------------------------------------------------------

    def discoveries(self, agent_id: str, episode: int, step: int, found: Sequence[Discovery],
                    agent_ids: Sequence[str]) -> bytes:
        return self._encode(self.DISCOVERIES, header=self._header(), agent_id=agent_id, episode=episode, step=step,
                            actions=[self._discovery(d, agent_ids) for d in found])

    def episode_summary(self, m: EpisodeMetrics) -> bytes:
        """Packed: the generic encoder's bytes (tests/core/test_views.py)."""
        return SUMMARY.pack(CDR_HEADER, *divmod(self.stamp_ns, 1_000_000_000), len(FRAME), FRAME, m.episode,
                            float(m.path_length), m.decisions, m.sample_complexity, m.new_actions,
                            float(m.episode_return), m.steps, bool(m.truncated), float(m.greedy_path_length),
                            int(m.greedy_reached), float(m.greedy_success))

    def occupancy_grid(self, tile_map: TileMap, tile: float = 1.0, origin: tuple[float, float] = (0.0, 0.0)) -> bytes:
        """The map for viewers: one cell per tile, ``tile`` metres wide (a tile task's: 1), corner (0, 0) at
        ``origin``; 100 = obstacle."""
        t = self._t
        info = t["nav_msgs/msg/MapMetaData"](
            map_load_time=self._time(self.stamp_ns), resolution=float(tile), width=tile_map.width,
            height=tile_map.height, origin=self._pose(float(origin[0]), float(origin[1]), 0.0))
        data = np.array([100 if ch == OBSTACLE else 0 for row in tile_map.rows for ch in row], dtype=np.int8)
        return self._encode("nav_msgs/msg/OccupancyGrid", header=self._header(), info=info, data=data)

    def path_markers(self, states: Sequence[State], episode: int) -> bytes:
        """A path for viewers: a line strip through the visited corners, labelled with its episode."""
        t = self._t
        header = self._header()
        marker = t["visualization_msgs/msg/Marker"](
            header=header, ns="adrl_path", id=0, type=4, action=0,  # LINE_STRIP, ADD
            pose=self._pose(0.0, 0.0, 0.0), scale=t["geometry_msgs/msg/Vector3"](x=0.1, y=0.0, z=0.0),
            color=t["std_msgs/msg/ColorRGBA"](r=0.1, g=0.4, b=0.9, a=1.0), lifetime=self._duration(0),
            frame_locked=False, points=[t["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.05) for x, y in states],
            colors=[], texture_resource="",
            texture=t["sensor_msgs/msg/CompressedImage"](header=header, format="", data=np.array([], dtype=np.uint8)),
            uv_coordinates=[], text=f"episode {episode}", mesh_resource="",
            mesh_file=t["visualization_msgs/msg/MeshFile"](filename="", data=np.array([], dtype=np.uint8)),
            mesh_use_embedded_materials=False)
        return self._encode("visualization_msgs/msg/MarkerArray", markers=[marker])

    def tf(self, transforms: Sequence[Any]) -> bytes:
        """A tf2_msgs/TFMessage of adrl.views.Transform's, stamped with the step's time.

        Packed with a layout precomputed per frame set (it is sent at every step); the
        bytes equal the generic encoder's (tests/core/test_views.py)."""
        pairs = tuple((tr.parent, tr.child) for tr in transforms)
        layout = self._tf_layouts.get(pairs)
        if layout is None:
            layout = self._tf_layouts[pairs] = TfLayout(pairs)
        return layout.pack(*divmod(self.stamp_ns, 1_000_000_000), transforms)

    def clock(self) -> bytes:
        """A rosgraph_msgs/Clock at the step's time."""
        return CLOCK.pack(CDR_HEADER, *divmod(self.stamp_ns, 1_000_000_000))

    def run_config(self, payload: str) -> bytes:
        """/adrl/run_config: the run's configuration and seed as JSON text."""
        return self._encode("std_msgs/msg/String", data=payload)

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
        try:
            if not self.PACKED:
                raise NotPlain
            stamp, episode, step, state, reward, terminal, truncated, joint, length, greedy = read_plain_state(raw)
        except NotPlain:
            return self._observation(raw, agent_ids, num_agents)
        self.stamp_ns = stamp
        if not math.isfinite(reward):
            raise ProtocolError(f"reward {reward} is not finite")
        obs = StateObservation(episode, step, to_state(state), reward, terminal, truncated, (), greedy)
        return obs, _previous(obs, joint, length, num_agents)

    def answer_fields(self, raw: bytes) -> tuple[str, int, int, list[int], list[tuple[list[int], list[int], int]]]:
        """(agent id, episode, step, action, discoveries as (state, joint values, component length)) of
        ActionComponent bytes; ProtocolError for bytes that are not one."""
        try:
            if not self.PACKED:
                raise NotPlain
            return (*read_plain_answer(raw), [])
        except NotPlain:
            msg = self.decode(raw, self.ANSWER)
        return (msg.agent_id, msg.episode, msg.step, msg.action.tolist(),
                [(d.state.tolist(), d.joint_action.tolist(), d.component_length) for d in msg.discoveries])

    def _observation(self, raw: bytes, agent_ids: Sequence[str],
                     num_agents: int) -> tuple[StateObservation, JointAction | None]:
        """The generic decoder's reading of a StepState (the one that relays discoveries, and anything odd)."""
        msg = self.decode(raw, self.STATE)
        self.stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec  # answer at the step's time
        if not np.isfinite(msg.reward):
            raise ProtocolError(f"reward {msg.reward} is not finite")
        if msg.greedy and len(msg.discoveries):
            raise ProtocolError("a greedy rollout's state relays no discoveries")
        discoveries = tuple(
            Discovery(agent_ids.index(d.agent_id) if d.agent_id in agent_ids else -1, d.episode, d.step,
                      self._point(d.state.tolist()), unflatten(d.joint_action.tolist(), d.component_length, num_agents,
                                                               self.number))
            for d in msg.discoveries
        )
        obs = StateObservation(msg.episode, msg.step, self._point(msg.state.tolist()), float(msg.reward),
                               bool(msg.terminal), bool(msg.truncated), discoveries, bool(msg.greedy))
        return obs, _previous(obs, msg.joint_action.tolist(), msg.component_length, num_agents, self.number)

    # --- internals -------------------------------------------------------------------

    def _encode(self, type_name: str, **fields: Any) -> bytes:
        return bytes(self.store.serialize_cdr(self._t[type_name](**fields), type_name))

    def _discovery(self, d: Discovery, agent_ids: Sequence[str]) -> Any:
        flat, length = flatten(d.joint)
        agent = agent_ids[d.agent] if 0 <= d.agent < len(agent_ids) else ""
        return self._t[self.DISCOVERY](
            agent_id=agent, episode=d.episode, step=d.step, state=self._array(d.state), joint_action=self._array(flat),
            component_length=length)

    def _time(self, ns: int) -> Any:
        sec, nanosec = divmod(ns, 1_000_000_000)
        return self._t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)

    def _duration(self, ns: int) -> Any:
        sec, nanosec = divmod(ns, 1_000_000_000)
        return self._t["builtin_interfaces/msg/Duration"](sec=sec, nanosec=nanosec)

    def _header(self) -> Any:
        return self._t["std_msgs/msg/Header"](stamp=self._time(self.stamp_ns), frame_id=MAP_FRAME)

    def _pose(self, x: float, y: float, z: float) -> Any:
        t = self._t
        return t["geometry_msgs/msg/Pose"](position=t["geometry_msgs/msg/Point"](x=x, y=y, z=z),
                                           orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0))



class PlaneWire(Wire):
    """The per-step messages of a continuous task: the Plane* types, points and displacements as float64 metres
    (the generic codec: a continuous run's steps are learners' Python work, not the wire's)."""

    STATE, ANSWER, TRANSITION, DISCOVERIES = (PLANE_STATE_TYPE, PLANE_ANSWER_TYPE, PLANE_TRANSITION_TYPE,
                                              PLANE_DISCOVERIES_TYPE)
    DISCOVERY = "adrl_interfaces/msg/PlaneDiscovery"
    PACKED = False
    number = float

    @staticmethod
    def _array(values: Sequence[float]) -> np.ndarray:
        return np.array(values, dtype=np.float64)

    @staticmethod
    def _point(values: Sequence[float]) -> Any:
        return to_point(values)
