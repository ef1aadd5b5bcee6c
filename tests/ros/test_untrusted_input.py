"""Forged and malformed messages on the run's topics are rejected, counted, and change nothing."""

from __future__ import annotations

import re
import threading
import time
from pathlib import Path

import pytest
import rclpy
from adrl_interfaces.msg import ActionComponent, StepState
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor

from adrl.names import ACTION_TOPIC, DIAGNOSTICS_TOPIC, STATE_TOPIC
from adrl.runtime.launcher import launch
from adrl_ros import qos
from tests.ros.runs import distributed_rows, in_process_rows

pytestmark = pytest.mark.ros
FORGERIES = 20
GARBAGE = b"\x00\x01\x00\x00\xff\xff\xff\x7fnot a message"


def test_forged_actions_are_rejected_and_counted(launch_config, tmp_path: Path, monkeypatch):
    config = launch_config(episodes=150, seed=11)  # long enough for mallory to be discovered first
    monkeypatch.setenv("ROS_DOMAIN_ID", str(config.domain_id))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init()
    node = rclpy.create_node("mallory")
    forge = node.create_publisher(ActionComponent, ACTION_TOPIC, qos.STEP)
    forge_state = node.create_publisher(StepState, STATE_TOPIC, qos.STEP)
    reports: dict[str, dict[str, int]] = {}
    forged = {"count": 0}

    def on_state(msg: StepState) -> None:
        # forge only once both agents and the environment have matched mallory's publishers: a run is
        # fast enough to pass many steps while discovery is still under way
        if forged["count"] >= FORGERIES or msg.step < 2:
            return
        if forge_state.get_subscription_count() < 2 or forge.get_subscription_count() < 1:
            return
        forged["count"] += 1
        for agent_id, action, step in (("mallory", [1], msg.step), ("x", [7], msg.step), ("y", [1], msg.step + 50)):
            forge.publish(ActionComponent(agent_id=agent_id, episode=msg.episode, step=step, action=action))
        forge_state.publish(StepState(episode=msg.episode + 100, step=0, state=[1, 1]))
        forge.publish(GARBAGE)  # bytes that are no message at all, on both lockstep topics
        forge_state.publish(GARBAGE)

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in msg.status:
            reports[status.name] = {kv.key: int(kv.value) for kv in status.values}

    node.create_subscription(StepState, STATE_TOPIC, on_state, qos.STEP)
    node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diagnostics, 100)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [executor.spin_once(0.05) for _ in iter(stop.is_set, True)], daemon=True)
    spinner.start()
    try:
        launch(config, tmp_path, env_overrides={"extra_subscribers": 1})  # wait for mallory to listen
        time.sleep(0.5)
    finally:
        stop.set()
        spinner.join(5)
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
    assert forged["count"] == FORGERIES
    env_counts = reports.get("adrl_env: rejected messages", {})
    # every forgery that arrived is refused under its reason: mallory is unknown, y's step+50 is a wrong
    # step, x's bad action is invalid, a duplicate of x's own answer, or (late) a wrong step
    assert 1 <= env_counts.get("unknown_agent", 0) <= FORGERIES, reports
    assert env_counts.get("wrong_step", 0) >= 1, reports
    assert env_counts.get("unknown_agent", 0) + env_counts.get("wrong_step", 0) + env_counts.get(
        "invalid_action", 0) + env_counts.get("duplicate", 0) <= 3 * FORGERIES, reports
    agent_logs = [(tmp_path / "logs" / f"agent_{a}.log").read_text() for a in ("x", "y")]
    assert any(re.search(r"rejected \(wrong_step\): got a state for episode 1\d\d step 0", log) for log in agent_logs), \
        "the agents refuse the forged state"
    assert "rejected (unknown_agent)" in (tmp_path / "logs" / "env.log").read_text()
    assert 1 <= env_counts.get("malformed", 0) <= FORGERIES, reports
    assert any(re.search(r"rejected \(malformed\): StepState: \d+ bytes that are not a valid adrl_interfaces/msg/"
                         r"StepState", log) for log in agent_logs), "the agents refuse bytes that are not a StepState"
    assert distributed_rows(tmp_path) == in_process_rows(config), "the run went on unchanged"
