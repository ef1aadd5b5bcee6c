"""The per-step codec speaks exactly rclpy's CDR, and refuses bytes that are not a message."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings, strategies as st
from rclpy.serialization import deserialize_message, serialize_message

from adrl.errors import ProtocolError
from adrl.messages import ANSWER_TYPE, STATE_TYPE, PlaneWire, Wire
from adrl.worlds.environment import Discovery, StateObservation
from adrl_interfaces.msg import ActionComponent, DiscoveredAction, PlaneAnswer, PlaneState, StepState, Transition

pytestmark = pytest.mark.ros
AGENTS = ("x", "y")
WIRE = Wire()

coordinate = st.integers(0, 40)
component = st.tuples(st.integers(-3, 3))
joint = st.tuples(component, component)
discovery = st.builds(Discovery, st.integers(0, 1), st.integers(0, 10**6), st.integers(0, 1000),
                      st.tuples(coordinate, coordinate), joint)
observation = st.builds(
    StateObservation, st.integers(0, 10**6), st.integers(1, 1000), st.tuples(coordinate, coordinate),
    st.floats(-1e6, 1e6), st.booleans(), st.booleans(), st.lists(discovery, max_size=3).map(tuple),
    greedy=st.just(False),
)
rollout_state = st.builds(
    StateObservation, st.integers(0, 10**6), st.integers(1, 1000), st.tuples(coordinate, coordinate), st.just(0.0),
    st.booleans(), st.booleans(), st.just(()), greedy=st.just(True))


@settings(max_examples=60, deadline=None)
@given(observation, joint)
def test_state_bytes_are_the_stepstate_rclpy_reads_and_back(obs: StateObservation, previous):
    raw = WIRE.state(obs, previous, AGENTS)
    msg = deserialize_message(raw, StepState)
    assert (msg.episode, msg.step, tuple(msg.state), msg.reward, msg.terminal, msg.truncated) == (
        obs.episode, obs.step, obs.state, obs.reward, obs.terminal, obs.truncated)
    assert (list(msg.joint_action), msg.component_length) == ([v for c in previous for v in c], 1)
    assert [(d.agent_id, tuple(d.state)) for d in msg.discoveries] == [(AGENTS[d.agent], d.state) for d in
                                                                      obs.discoveries]
    assert msg.header.stamp.sec > 0
    # what rclpy itself serialises decodes to the same observation
    assert WIRE.observation(serialize_message(msg), AGENTS, 2) == (obs, previous)


@settings(max_examples=30, deadline=None)
@given(rollout_state, joint)
def test_a_greedy_rollout_state_reads_back_and_carries_no_joint_action(obs: StateObservation, previous):
    msg = deserialize_message(WIRE.state(obs, None, AGENTS), StepState)
    assert msg.greedy and not len(msg.joint_action)
    assert WIRE.observation(serialize_message(msg), AGENTS, 2) == (obs, None)
    with pytest.raises(ProtocolError, match="a greedy rollout carries no previous joint action"):
        WIRE.observation(WIRE.state(obs, previous, AGENTS), AGENTS, 2)


@settings(max_examples=60, deadline=None)
@given(observation, st.one_of(st.none(), component), st.lists(discovery, max_size=3))
def test_answer_bytes_are_the_actioncomponent_rclpy_reads_and_back(obs, action, found):
    raw = WIRE.answer("y", obs, action, found, AGENTS)
    msg = deserialize_message(raw, ActionComponent)
    assert (msg.agent_id, msg.episode, msg.step, tuple(msg.action)) == ("y", obs.episode, obs.step, action or ())
    assert [(d.agent_id, d.episode, d.step, tuple(d.state), list(d.joint_action)) for d in msg.discoveries] == [
        (AGENTS[d.agent], d.episode, d.step, d.state, [v for c in d.joint for v in c]) for d in found]
    decoded = WIRE.decode(serialize_message(msg), ANSWER_TYPE)
    assert (decoded.agent_id, decoded.action.tolist()) == ("y", list(action or ()))


@settings(max_examples=30, deadline=None)
@given(observation, joint, observation, st.floats(0, 100), observation)
def test_transition_bytes_are_the_transition_rclpy_reads(before, executed, after, distance, aimed):
    msg = deserialize_message(WIRE.transition(before, executed, after, distance, aimed.state), Transition)
    assert (msg.episode, msg.step, tuple(msg.state), list(msg.joint_action), msg.component_length) == (
        before.episode, before.step, before.state, [v for c in executed for v in c], 1)
    assert (msg.reward, tuple(msg.next_state), msg.terminal, msg.distance, tuple(msg.intended_state)) == (
        after.reward, after.state, after.terminal, distance, aimed.state)


def test_step_zero_has_no_previous_joint_action():
    obs = StateObservation(4, 0, (1, 2), 0.0, False, False, ())
    assert WIRE.observation(WIRE.state(obs, None, AGENTS), AGENTS, 2) == (obs, None)


def _state_bytes() -> bytes:
    return serialize_message(StepState(episode=1, step=3, state=[1, 2], joint_action=[1, -1], component_length=1,
                                       discoveries=[DiscoveredAction(agent_id="x", state=[1, 1],
                                                                     joint_action=[1, 1], component_length=1)]))


@pytest.mark.parametrize("raw, why", [
    (b"", "empty"),
    (b"\x00\x01\x00\x00", "header only"),
    (_state_bytes()[:-9], "truncated"),
    (_state_bytes() + b"\x00" * 16, "trailing bytes"),
    (b"\x00\x07\x00\x00" + _state_bytes()[4:], "unknown encapsulation"),
    (_state_bytes()[:28] + (10**9).to_bytes(4, "little") + _state_bytes()[32:], "forged sequence length"),
])
def test_bytes_that_are_not_a_stepstate_are_refused_by_name(raw: bytes, why: str):
    with pytest.raises(ProtocolError, match=rf"{len(raw)} bytes that are not a valid {STATE_TYPE}"):
        WIRE.observation(raw, AGENTS, 2)


@pytest.mark.parametrize("field, value, expected", [
    ("reward", math.nan, "reward nan is not finite"),
    ("state", [1, 2, 3], "a state has 2 coordinates"),
    ("component_length", 2, "does not hold 2 components"),
])
def test_well_formed_but_wrong_stepstates_are_refused(field: str, value, expected: str):
    msg = deserialize_message(_state_bytes(), StepState)
    setattr(msg, field, value)
    with pytest.raises(ProtocolError, match=expected):
        WIRE.observation(serialize_message(msg), AGENTS, 2)


def test_every_recorded_message_is_what_rclpy_reads():
    """The rarer messages come from the same codec as the per-step ones: rclpy reads each one back."""
    from nav_msgs.msg import OccupancyGrid
    from std_msgs.msg import String
    from visualization_msgs.msg import Marker, MarkerArray

    from adrl.maps import shipped_map
    from adrl.worlds.environment import EpisodeMetrics
    from adrl_interfaces.msg import Discoveries, EpisodeSummary

    metrics = EpisodeMetrics(4, 12.5, 9, 81, 3, 1.0, 120, False)
    summary = deserialize_message(WIRE.episode_summary(metrics), EpisodeSummary)
    assert (summary.episode, summary.path_length, summary.decisions, summary.sample_complexity, summary.new_actions,
            summary.episode_return, summary.steps, summary.truncated) == (4, 12.5, 9, 81, 3, 1.0, 120, False)
    found = [Discovery(1, 4, 7, (2, 3), ((1,), (2,)))]
    relayed = deserialize_message(WIRE.discoveries("y", 4, 7, found, AGENTS), Discoveries)
    assert relayed.agent_id == "y" and [(tuple(d.state), list(d.joint_action)) for d in relayed.actions] == \
        [((2, 3), [1, 2])]
    tile_map = shipped_map("box9")
    grid = deserialize_message(WIRE.occupancy_grid(tile_map), OccupancyGrid)
    assert (grid.header.frame_id, grid.info.width, grid.info.height, grid.info.resolution) == ("map", 9, 9, 1.0)
    assert list(grid.data).count(100) == sum(row.count("#") for row in tile_map.rows)
    markers = deserialize_message(WIRE.path_markers([(1, 1), (2, 2)], 4), MarkerArray)
    (marker,) = markers.markers
    assert marker.type == Marker.LINE_STRIP and [(p.x, p.y) for p in marker.points] == [(1.0, 1.0), (2.0, 2.0)]
    assert marker.text == "episode 4" and marker.header.frame_id == "map"
    assert deserialize_message(WIRE.run_config('{"seed": 1}'), String).data == '{"seed": 1}'


def test_a_plain_state_as_dds_delivers_it_takes_the_tag_check_and_the_fast_reader(ros_env, monkeypatch):
    """DDS pads a payload sent to another process to a multiple of 4 bytes. A StepState ends in its tags'
    length and tags, so it reaches another process exactly as published: each agent's tag check finds its
    tag at the end (adrl/auth/tags.py), and the fast reader takes it (it once sent every received state to
    the generic decoder, when states ended in a bool and arrived padded)."""
    import subprocess
    import sys
    import time

    import rclpy

    from adrl.auth import state_tag_problem
    from adrl.cdr_layouts import read_plain_state
    from adrl_ros import qos

    keys = [bytes([1]) * 32, bytes([2]) * 32]
    raw = WIRE.state(StateObservation(3, 5, (2, 3), -1.0, False, False, ()), ((1,), (0,)), AGENTS, keys)
    publisher = subprocess.Popen([sys.executable, "-c", PUBLISH_REPEATEDLY, raw.hex()], env=ros_env)
    for key in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
        monkeypatch.setenv(key, ros_env[key])
    rclpy.init()
    try:
        node = rclpy.create_node("padding_probe")
        received: list[bytes] = []
        node.create_subscription(StepState, "/padding_probe", received.append, qos.STEP, raw=True)
        deadline = time.monotonic() + 60
        while not received and time.monotonic() < deadline and publisher.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.1)
        assert received, "nothing arrived from the publishing process within 60 s"
        got = received[0]
        assert len(got) % 4 == 0 and got == raw
        assert [state_tag_problem(key, got, i, 2) for i, key in enumerate(keys)] == [None, None]
        assert read_plain_state(got) == read_plain_state(raw)
        assert WIRE.observation(got, AGENTS, 2) == WIRE.observation(raw, AGENTS, 2)
        node.destroy_node()
    finally:
        rclpy.shutdown()
        publisher.kill()
        publisher.wait()


PUBLISH_REPEATEDLY = """
import sys, time, rclpy
from adrl_interfaces.msg import StepState
from adrl_ros import qos
rclpy.init()
node = rclpy.create_node("padding_source")
publisher = node.create_publisher(StepState, "/padding_probe", qos.STEP)
while True:
    if publisher.get_subscription_count():
        publisher.publish(bytes.fromhex(sys.argv[1]))
    time.sleep(0.05)
"""


PLANE_WIRE = PlaneWire()
real = st.floats(-1e3, 1e3, allow_nan=False)
point = st.tuples(real, real)
plane_discovery = st.builds(Discovery, st.just(0), st.integers(0, 10**6), st.integers(0, 1000), point,
                            st.tuples(point))
plane_observation = st.builds(
    StateObservation, st.integers(0, 10**6), st.integers(1, 1000), point, st.floats(-1e6, 1e6), st.booleans(),
    st.booleans(), st.lists(plane_discovery, max_size=3).map(tuple), greedy=st.just(False))


@settings(max_examples=40, deadline=None)
@given(plane_observation, point)
def test_a_continuous_tasks_state_and_answer_are_the_plane_types_rclpy_reads_and_back(obs: StateObservation, step):
    """PlaneState and PlaneAnswer, float64 to the last bit both ways (what a bag of a continuous run holds)."""
    raw = PLANE_WIRE.state(obs, (step,), ["robot"])
    msg = deserialize_message(raw, PlaneState)
    assert (tuple(msg.state), tuple(msg.joint_action), msg.component_length) == (obs.state, step, 2)
    assert [tuple(d.joint_action) for d in msg.discoveries] == [d.joint[0] for d in obs.discoveries]
    assert PLANE_WIRE.observation(serialize_message(msg), ["robot"], 1) == (obs, (step,))
    answer = deserialize_message(PLANE_WIRE.answer("robot", obs, step, list(obs.discoveries), ["robot"]), PlaneAnswer)
    assert (answer.agent_id, tuple(answer.action)) == ("robot", step)
    assert PLANE_WIRE.answer_fields(serialize_message(answer))[3] == list(step)
