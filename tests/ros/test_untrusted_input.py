"""Forged and malformed messages on the run's topics are rejected, counted, and change nothing."""

from __future__ import annotations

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
        if forged["count"] >= 3 or msg.step < 2:
            return
        if forge.get_subscription_count() < 1 or forge_state.get_subscription_count() < 2:
            return  # not every target has discovered mallory yet
        forged["count"] += 1
        for agent_id, action, step in (("mallory", [1], msg.step), ("x", [7], msg.step), ("y", [1], msg.step + 50)):
            forge.publish(ActionComponent(agent_id=agent_id, episode=msg.episode, step=step, action=action))
        forge_state.publish(StepState(episode=msg.episode + 1000, step=0, state=[1, 1]))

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
    assert forged["count"] == 3
    env_counts = reports.get("adrl_env: rejected messages", {})
    assert env_counts.get("unknown_agent", 0) == 3, reports
    # y's step+50 is always a wrong step; x's bad action is invalid, a duplicate of x's own answer,
    # or (when it arrives after the step moved on) a wrong step
    others = sum(env_counts.get(k, 0) for k in ("wrong_step", "invalid_action", "duplicate"))
    assert others == 6 and env_counts.get("wrong_step", 0) >= 3, reports
    agent_logs = [(tmp_path / "logs" / f"agent_{a}.log").read_text() for a in ("x", "y")]
    assert all("rejected (wrong_step): got a state for episode 100" in log for log in agent_logs), \
        "each agent refuses the forged state"
    assert "rejected (unknown_agent)" in (tmp_path / "logs" / "env.log").read_text()
    assert distributed_rows(tmp_path) == in_process_rows(config), "the run went on unchanged"
