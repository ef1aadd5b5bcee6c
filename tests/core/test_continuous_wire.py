"""A continuous task's messages and its step protocol's checks: points and displacements in float64 metres, to the
last bit, and every bad value refused in one line naming it (what the nodes rely on: tests/ros/test_continuous_nodes.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adrl.continuous.environment import PlaneEnvironment
from adrl.continuous.plane import plane_of
from adrl.continuous.plane_task import PlaneTask, plane_task
from adrl.errors import ProtocolError
from adrl.maps import shipped_map
from adrl.messages import PLANE_ANSWER_TYPE, PLANE_STATE_TYPE, PlaneWire
from adrl.protocol.env_side import EnvProtocol, RejectedInput
from adrl.worlds.environment import Discovery, StateObservation

WIRE = PlaneWire()
PLANE = plane_of(shipped_map("g1"))
TASK = plane_task(PLANE, "continuous-navigation", 1)
POINT = (1.0 / 3.0, math.pi)
STEP = (0.7071067811865476, -0.7071067811865475)


def test_a_state_and_an_answer_carry_their_floats_to_the_last_bit():
    found = (Discovery(0, 3, 5, (2.25, 1e-9), ((0.1 + 0.2, -7.5),)),)
    obs = StateObservation(3, 6, POINT, 1.0, True, False, found)
    raw = WIRE.state(obs, ((STEP,)), ["robot"], [b"k" * 32])
    back, previous = WIRE.observation(raw, ["robot"], 1)
    assert back == obs and previous == (STEP,)
    answer = WIRE.answer("robot", obs, STEP, list(found), ["robot"], b"k" * 32)
    agent, episode, step, action, items = WIRE.answer_fields(answer)
    assert (agent, episode, step, tuple(action)) == ("robot", 3, 6, STEP)
    assert items == [([2.25, 1e-9], [0.1 + 0.2, -7.5], 2)]


@pytest.mark.parametrize("bad", [(math.nan, 1.0), (1.0, math.inf), (1.0,)])
def test_a_state_whose_point_is_not_two_finite_numbers_is_refused_in_one_line(bad):
    raw = WIRE._encode(PLANE_STATE_TYPE, header=WIRE._header(), episode=0, step=0, state=np.array(bad), reward=0.0,
                       terminal=False, truncated=False, joint_action=np.zeros(0), component_length=0, discoveries=[],
                       greedy=False, tags=np.zeros(0, np.uint8))
    with pytest.raises(ProtocolError, match=r"^a point has 2 finite coordinates \(x, y\), got \[") as refused:
        WIRE.observation(raw, ["robot"], 1)
    assert "\n" not in str(refused.value)


def test_truncated_bytes_are_no_message():
    raw = WIRE.answer("robot", StateObservation(0, 1, POINT, 0.0, False, False, ()), STEP, [], ["robot"])
    with pytest.raises(ProtocolError, match=f"bytes that are not a valid {PLANE_ANSWER_TYPE}"):
        WIRE.answer_fields(raw[:-7])


def test_the_frame_the_registration_carries_gives_the_task_back():
    assert PlaneTask.of_frame(TASK.kind, 1, list(TASK.frame)) == TASK
    with pytest.raises(ProtocolError, match=r"9 finite numbers \(origin_x, origin_y, width"):
        PlaneTask.of_frame(TASK.kind, 1, [*TASK.frame[:-1], math.nan])
    assert (TASK.atomic_actions == PLANE.atomic_actions).all(), "agent and environment agree on the headings' bits"


def protocol() -> tuple[EnvProtocol, StateObservation]:
    env = PlaneEnvironment(PLANE, TASK, 100)
    side = EnvProtocol(env, ["robot"], 3)
    return side, side.start()


@pytest.mark.parametrize("action, reason, says", [
    ((0.5, 0.5), "invalid_action", "action [0.5, 0.5] of agent 0 is not one of its 8 actions at"),
    ((math.nan, 0.0), "invalid_action", "action [nan, 0.0] of agent 0 is not one of its 8 actions at"),
    ((1.0,), "malformed", "an action has 2 entries, got 1: [1.0]"),
])
def test_an_answer_outside_the_robots_actions_is_refused(action, reason, says):
    side, obs = protocol()
    with pytest.raises(RejectedInput, match=None) as refused:
        side.offer("robot", obs.episode, obs.step, action)
    assert refused.value.reason == reason and says in str(refused.value)


@pytest.mark.parametrize("state, joint, reason, says", [
    ((99.0, 1.0), (1.0, 0.0), "malformed", "state [99.0, 1.0] is not a point of the plane"),
    ((math.nan, 1.0), (1.0, 0.0), "malformed", "state [nan, 1.0] is not a point of the plane"),
    ((0.5, 0.5), (0.0, 0.0), "infeasible", "is not a feasible move"),
    ((0.5, 0.5), (-5.0, 0.0), "infeasible", "is not a feasible move"),
])
def test_a_discovery_off_the_plane_or_into_an_obstacle_is_dropped_and_the_answer_stands(state, joint, reason, says):
    side, obs = protocol()
    heading = tuple(TASK.atomic_actions[0].tolist())
    side.offer("robot", obs.episode, obs.step, heading, [(state, list(joint), 2)])
    dropped = side.take_dropped()
    assert [d.reason for d in dropped] == [reason] and says in str(dropped[0]), dropped
    assert side.observation is not None and side.observation.step == 1, "the step went on"
