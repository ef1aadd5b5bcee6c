"""Forged and malformed messages on the run's topics are rejected, counted, and change nothing."""

from __future__ import annotations

import dataclasses
import re
import subprocess
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
import rclpy
from adrl_interfaces.msg import ActionComponent, StepState
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor

from adrl.names import ACTION_TOPIC, DIAGNOSTICS_TOPIC, STATE_TOPIC
from adrl.runtime.launch_config import LaunchConfig
from adrl.runtime.launcher import RunStopped, episodes_done, launch
from adrl_ros import qos
from tests.conftest import hold_domain
from tests.ros.runs import distributed_rows, in_process_rows

pytestmark = pytest.mark.ros
FORGERIES = 20
GARBAGE = b"\x00\x01\x00\x00\xff\xff\xff\x7fnot a message"


@dataclass
class ForgedRun:
    config: LaunchConfig
    out: Path
    forged: int
    env_counts: dict[str, int]

    def agent_log(self, agent: str) -> str:
        return (self.out / "logs" / f"agent_{agent}.log").read_text()


@pytest.fixture(scope="module")
def forged_run(tmp_path_factory) -> ForgedRun:
    """A run that goes on until mallory has forged and every refusal is seen; then it is stopped and its
    finished episodes can be compared with the same episodes in-process."""
    tmp_path = tmp_path_factory.mktemp("forged")
    domain, lock = hold_domain()
    base = LaunchConfig.load(Path(__file__).resolve().parents[2] / "launch" / "box_pushing.yaml")
    config = dataclasses.replace(base, domain_id=domain, record=False, episodes=10**6, seed=11)
    with pytest.MonkeyPatch.context() as monkeypatch:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
        monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        try:
            return _forge_during_a_run(config, tmp_path)
        finally:
            lock.close()


def _forge_during_a_run(config: LaunchConfig, tmp_path: Path) -> ForgedRun:
    rclpy.init()
    node = rclpy.create_node("mallory")
    forge = node.create_publisher(ActionComponent, ACTION_TOPIC, qos.STEP)
    forge_state = node.create_publisher(StepState, STATE_TOPIC, qos.STEP)
    reports: dict[str, dict[str, int]] = {}
    forged = {"count": 0}
    logs = tmp_path / "logs"

    def on_state(msg: StepState) -> None:
        # forge only once both agents (and mallory's own subscription) and the environment have matched
        # mallory's publishers: until then a forgery could simply not arrive
        if forged["count"] >= FORGERIES or msg.step < 2:
            return
        if forge_state.get_subscription_count() < 3 or forge.get_subscription_count() < 1:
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

    def everything_refused() -> bool:
        env_counts = reports.get(ENV_REPORT, {})
        agent_logs = [(logs / f"agent_{a}.log").read_text() for a in ("x", "y")]
        return forged["count"] == FORGERIES and all(env_counts.get(k, 0) >= 1 for k in (
            "unknown_agent", "wrong_step", "malformed")) and all(
            STATE_REFUSAL.search(log) and GARBAGE_REFUSAL.search(log) for log in agent_logs)

    # a reliable reader of the states: if mallory falls behind, the environment waits for it
    node.create_subscription(StepState, STATE_TOPIC, on_state, qos.STEP)
    node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diagnostics, 100)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    stop = threading.Event()

    def spin_then_stop_the_run() -> None:
        deadline, stopping, checked = time.monotonic() + 240, False, 0.0
        while not stop.is_set():
            try:
                executor.spin_once(0.05)
            except Exception as err:  # noqa: BLE001 - stop the run at once and say why, instead of hanging
                reports["mallory failed"] = {repr(err): 1}
                checked = deadline = 0.0
            if stopping or time.monotonic() - checked < 0.5:  # keep reading states; look at the logs now and then
                continue
            checked = time.monotonic()
            if checked > deadline or (logs.exists() and everything_refused() and episodes_done(tmp_path) >= 5):
                subprocess.run(["pkill", "-INT", "-f", f"env_node .*{tmp_path}"])
                stopping = True

    spinner = threading.Thread(target=spin_then_stop_the_run, daemon=True)
    spinner.start()
    try:
        with pytest.raises(RunStopped):
            launch(config, tmp_path, env_overrides={"extra_subscribers": 1})  # wait for mallory to listen
    finally:
        stop.set()
        spinner.join(5)
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown()
    assert everything_refused(), (forged, reports)
    return ForgedRun(config, tmp_path, forged["count"], reports[ENV_REPORT])


def test_each_kind_of_forged_answer_is_refused_under_its_reason(forged_run: ForgedRun):
    # mallory is unknown, y's step + 50 is a wrong step, the garbage is malformed
    assert {k: forged_run.env_counts.get(k, 0) >= 1 for k in ("unknown_agent", "wrong_step", "malformed")} == \
        {"unknown_agent": True, "wrong_step": True, "malformed": True}
    assert "rejected (unknown_agent): agent id 'mallory' is not one of ['x', 'y']" in \
        (forged_run.out / "logs" / "env.log").read_text()


def test_refusals_never_outnumber_the_forgeries(forged_run: ForgedRun):
    # only mallory sends an unknown id (once a round), and only mallory sends malformed answers: its
    # garbage, and x's push when the step it forges for ends an episode (an answer there carries no action); a refusal
    # is counted once, and nothing real is refused under these reasons
    counts = forged_run.env_counts
    assert counts["unknown_agent"] <= FORGERIES and counts["malformed"] <= 2 * FORGERIES, counts


def test_the_agents_refuse_forged_and_malformed_states(forged_run: ForgedRun):
    for agent in ("x", "y"):
        assert STATE_REFUSAL.search(forged_run.agent_log(agent)) and GARBAGE_REFUSAL.search(forged_run.agent_log(agent))


def test_the_run_goes_on_unchanged(forged_run: ForgedRun):
    rows = distributed_rows(forged_run.out)
    assert len(rows) >= 5 and rows == in_process_rows(forged_run.config, len(rows))


ENV_REPORT = "adrl_env: rejected messages"
STATE_REFUSAL = re.compile(r"rejected \(wrong_step\): got a state for episode \d+ step 0")
GARBAGE_REFUSAL = re.compile(r"rejected \(malformed\): StepState: \d+ bytes that are not a valid "
                             r"adrl_interfaces/msg/StepState")
