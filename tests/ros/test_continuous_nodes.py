"""The continuous navigation task as nodes: points, displacements and costs in metres on the topics and the
oracle's service, recorded as the Plane* types, and the numbers of the in-process run and of the compiled run."""

from __future__ import annotations

import dataclasses
import math
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from adrl.logs.reader import iter_raw, read_episodes
from adrl.maps import resolve_map
from adrl.messages import PLANE_STATE_TYPE, PLANE_TRANSITION_TYPE, PlaneWire
from adrl.names import JOINT_ACTION_TOPIC, RECORDING_FILE, STATE_TOPIC, TF_TOPIC
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.launcher import episodes_done, launch
from tests.conftest import hold_domain
from tests.core.test_continuous import compiled_rows
from tests.ros.runs import distributed_rows, in_process_rows, wait_for
from tests.ros.test_faults import assert_whole, pid_of, undisturbed

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]


def launched(tmp_path_factory, name: str, seed: int) -> tuple[LaunchConfig, Path]:
    """A short recorded launch of ``launch/NAME`` (8 episodes, greedy rollouts after the 4th and the 8th)."""
    out = tmp_path_factory.mktemp(name.split(".")[0])
    domain, lock = hold_domain()
    config = dataclasses.replace(LaunchConfig.load(ROOT / "launch" / name), episodes=8, greedy_every=4, seed=seed,
                                 record=True, domain_id=domain)
    try:
        result = launch(config, out)
    finally:
        lock.close()
    assert result.lost == {}, "every message the environment published is in the file"
    return config, out


@pytest.fixture(scope="module")
def plane_run(tmp_path_factory) -> tuple[LaunchConfig, Path]:
    return launched(tmp_path_factory, "continuous_navigation.yaml", 4)


@pytest.fixture(scope="module")
def team_run(tmp_path_factory) -> tuple[LaunchConfig, Path]:
    return launched(tmp_path_factory, "continuous_box_pushing.yaml", 6)


def test_the_nodes_learn_what_the_in_process_and_the_compiled_runs_learn(plane_run):
    config, out = plane_run
    rows = distributed_rows(out)
    assert len(rows) == config.episodes
    assert rows == in_process_rows(config) == compiled_rows(config)
    assert sum(r[4] for r in rows[-1:]) > 0, "the robot discovered displacements (the oracle answered the agent)"


def test_a_pushing_team_of_nodes_learns_what_the_in_process_and_the_compiled_team_learn(team_run):
    config, out = team_run
    rows = distributed_rows(out)
    assert len(rows) == config.episodes and rows == in_process_rows(config) == compiled_rows(config)
    assert rows[-1][4] > 0, "the team discovered joint pushes (the oracle answered both agents)"


def test_the_box_moves_by_the_teams_pushes_in_the_recording_and_in_tf(team_run):
    config, out = team_run
    wire, plane = PlaneWire(), config.world.plane(resolve_map(config.world.map))
    moves, boxes = [], []
    for topic, type_name, _, _, raw in iter_raw(out / RECORDING_FILE, {JOINT_ACTION_TOPIC, TF_TOPIC}):
        msg = wire.decode(raw, type_name)
        if topic == JOINT_ACTION_TOPIC:
            moves.append(msg)
        else:
            boxes += [(t.transform.translation.x, t.transform.translation.y) for t in msg.transforms
                      if t.child_frame_id == "box"]
    assert moves and all(m.component_length == 2 for m in moves)
    for move in moves:  # pushes (axis, count): the box moves by their sum, stops at the goal, or stays
        pushes = [tuple(move.joint_action[i:i + 2]) for i in range(0, len(move.joint_action), 2)]
        dx = sum(count for axis, count in pushes if axis == 0) * plane.step_length
        dy = sum(count for axis, count in pushes if axis == 1) * plane.step_length
        moved = (move.next_state[0] - move.state[0], move.next_state[1] - move.state[1])
        assert move.terminal or moved == (0.0, 0.0) or moved == pytest.approx((dx, dy), abs=1e-12)
    assert boxes[0] == plane.start and {tuple(m.next_state) for m in moves} <= set(boxes)


def test_the_recording_holds_points_and_displacements_in_metres(plane_run):
    config, out = plane_run
    wire, plane = PlaneWire(), config.world.plane(resolve_map(config.world.map))
    types: dict[str, str] = {}
    states, moves, frames = [], [], []
    for topic, type_name, _, _, raw in iter_raw(out / RECORDING_FILE, {STATE_TOPIC, JOINT_ACTION_TOPIC, TF_TOPIC}):
        types[topic] = type_name
        msg = wire.decode(raw, type_name)
        {STATE_TOPIC: states, JOINT_ACTION_TOPIC: moves, TF_TOPIC: frames}[topic].append(msg)
    assert types == {STATE_TOPIC: PLANE_STATE_TYPE, JOINT_ACTION_TOPIC: PLANE_TRANSITION_TYPE,
                     TF_TOPIC: "tf2_msgs/msg/TFMessage"}
    assert tuple(states[0].state) == plane.start and states[0].step == 0
    assert any(x != round(x) for s in states for x in s.state), "the robot stands between the lattice's corners"
    for move in moves:  # each joint action moved by its displacement, stopped at the goal, or was blocked
        (dx, dy), start, end = move.joint_action, move.state, move.next_state
        moved = (end[0] - start[0], end[1] - start[1])
        if move.terminal:
            assert math.dist(end, plane.goal) == pytest.approx(plane.goal_radius, abs=1e-9)
        else:
            assert moved == (0.0, 0.0) or moved == pytest.approx((dx, dy), abs=1e-12)
        assert move.distance == pytest.approx(math.hypot(*moved))
    robot = [(t.transform.translation.x, t.transform.translation.y) for f in frames for t in f.transforms
             if t.child_frame_id == "agent_robot"]
    assert robot[0] == plane.start and set(robot) >= {tuple(s.state) for s in states if s.step > 0} - {plane.start}
    assert [m.path_length for m in read_episodes(out / RECORDING_FILE)] == [r[1] for r in distributed_rows(out)]



RUN = """
world: {{task: {task}, map: {map}, max_decisions: 1000}}
episodes: {episodes}
greedy_every: 10
checkpoint_every: 5
max_restarts: 4
step_timeout: 3.0
domain_id: {domain}
record: true
learner: {{alpha: 0.125, gamma: 0.9, epsilon: 0.15}}
agents: {agents}
"""
ROBOT = dict(task="continuous-navigation", map="g1", agents="[{id: robot, learner: sarsa-ad@0}]")
TEAM = dict(task="continuous-box-pushing", map="box9",
            agents="[{id: x, learner: jal-ad@0.1}, {id: y, learner: jal-ad@0.1}]")


@pytest.mark.parametrize("run, faults", [(ROBOT, ("agent_node",)), (TEAM, ("agent_node .*adrl_agent_y", "env_node"))],
                         ids=["robot", "team"])
def test_a_continuous_run_survives_killed_nodes_and_ends_with_the_undisturbed_numbers(tmp_path: Path, run, faults,
                                                                                     worker_domain: int):
    """Nodes killed, each when the run has gone on from the last restart: the launcher brings every node
    back from the last checkpoint (the plane's environment, each learner's weights, sets and counts), and the run
    ends with the undisturbed run's episodes.csv, every episode once in the recording."""
    episodes = 7 * len(faults) + 20
    launch_file = tmp_path / "run.yaml"
    launch_file.write_text(RUN.format(episodes=episodes, domain=worker_domain, **run))
    out, stdout = tmp_path / "killed", tmp_path / "launcher.out"
    with open(stdout, "w") as said_to:
        proc = subprocess.Popen([sys.executable, "-m", "adrl.cli", "launch", str(launch_file), "--out", str(out)],
                                stdout=said_to, stderr=subprocess.STDOUT, text=True, start_new_session=True)

    def restarts() -> list[str]:
        return [line for line in stdout.read_text().splitlines() if line.startswith("adrl: restart ")]

    going_on_from = 0
    for number, who in enumerate(faults, start=1):
        wait_for(lambda: episodes_done(out) >= going_on_from + 7 or proc.poll() is not None,  # noqa: B023 - now
                 timeout=240, what=f"7 episodes past the checkpoint after {going_on_from}")
        assert proc.poll() is None, stdout.read_text()
        os.kill(pid_of(f"{who}.*{out}"), signal.SIGKILL)
        wait_for(lambda: len(restarts()) >= number or proc.poll() is not None, timeout=120,  # noqa: B023 - now
                 what=f"restart {number} ({who})")
        going_on_from = int(re.search(r"from the checkpoint after (\d+) episodes", restarts()[-1]).group(1))
    assert proc.wait(timeout=600) == 0, stdout.read_text()
    assert len(restarts()) == len(faults), stdout.read_text()
    assert_whole(out, undisturbed(launch_file, tmp_path), episodes)
