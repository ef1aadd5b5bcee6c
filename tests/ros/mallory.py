"""Mallory: a process that forges answers and states during a run, then stops the run once every refusal is seen.

Besides junk and unknown ids it makes the three attacks a tester on the same domain made before
answers were tagged (adrl/auth.py), all under agent x's valid id and with a made-up tag:
the valid empty answer plus two feasible fake discoveries at each episode's end, an answer for x at
every step, and answers for x's next step before it comes.

Run as ``python -m tests.ros.mallory RUN_FOLDER FORGERIES`` in the run's ROS domain. It is a process
of its own (not a thread of pytest), so nothing in the test process competes with its spinning. It
prints one JSON line: how many rounds it forged and the environment's last rejection report.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor

from adrl.names import ACTION_TOPIC, DIAGNOSTICS_TOPIC, STATE_TOPIC
from adrl.runtime.launcher import episodes_done
from adrl_interfaces.msg import ActionComponent, DiscoveredAction, StepState
from adrl_ros import qos

GARBAGE = b"\x00\x01\x00\x00\xff\xff\xff\x7fnot a message"
ENV_REPORT = "adrl_env: rejected messages"
STATE_REFUSAL = re.compile(r"rejected \(wrong_step\): got a state for episode \d+ step 0")
GARBAGE_REFUSAL = re.compile(r"rejected \(malformed\): StepState: \d+ bytes that are not a valid "
                             r"adrl_interfaces/msg/StepState")
OFF_MAP_REFUSAL = re.compile(r"rejected \(malformed\): StepState: state \[1000000, 3\] is not a corner of the "
                             r"9 x 9 map")
"""A state off the map is refused before the learner sees it (the compiled learners index arrays with it)."""
GREEDY_REFUSAL = re.compile(r"rejected \(wrong_step\): got a state for episode \d+ step \d+ \(greedy rollout\), "
                            r"expected episode \d+ step \d+")
"""A forged greedy-rollout state in the middle of an episode: the agent neither answers it greedily nor learns."""
GIVE_UP_AFTER = 240.0
"""Seconds after which mallory stops the run anyway (the test then fails, naming what was missing)."""


def main(out: Path, forgeries: int) -> None:
    rclpy.init()
    node = rclpy.create_node("mallory")
    forge = node.create_publisher(ActionComponent, ACTION_TOPIC, qos.STEP)
    forge_state = node.create_publisher(StepState, STATE_TOPIC, qos.STEP)
    reports: dict[str, dict[str, int]] = {}
    forged = 0
    logs = out / "logs"

    def on_state(msg: StepState) -> None:
        # forge only once both agents (and mallory's own subscription) and the environment have matched
        # mallory's publishers: until then a forgery could simply not arrive
        nonlocal forged
        if forged >= forgeries:
            return
        if forge.get_subscription_count() >= 1:  # the attacks under x's id, on every state
            made_up = list(os.urandom(32))
            if msg.terminal or msg.truncated:
                fakes = [DiscoveredAction(agent_id="x", episode=msg.episode, step=max(0, msg.step - 2),
                                          state=list(msg.state), joint_action=[1, 0], component_length=1)
                         for _ in range(2)]
                forge.publish(ActionComponent(agent_id="x", episode=msg.episode, step=msg.step, action=[],
                                              discoveries=fakes, tag=made_up))
            else:
                forge.publish(ActionComponent(agent_id="x", episode=msg.episode, step=msg.step, action=[1],
                                              tag=made_up))
                forge.publish(ActionComponent(agent_id="x", episode=msg.episode, step=msg.step + 1, action=[-1],
                                              tag=made_up))
        if msg.step < 2 or msg.greedy:
            return
        if forge_state.get_subscription_count() < 3 or forge.get_subscription_count() < 1:
            return
        forged += 1
        for agent_id, action, step in (("mallory", [1], msg.step), ("x", [7], msg.step), ("y", [1], msg.step + 50)):
            forge.publish(ActionComponent(agent_id=agent_id, episode=msg.episode, step=step, action=action))
        forge_state.publish(StepState(episode=msg.episode + 100, step=0, state=[1, 1]))
        forge_state.publish(StepState(episode=msg.episode + 1, step=0, state=[10**6, 3]))
        if not (msg.terminal or msg.truncated):  # the next step's number, as if a rollout had begun
            forge_state.publish(StepState(episode=msg.episode, step=msg.step + 1, state=list(msg.state), greedy=True))
        forge.publish(GARBAGE)  # bytes that are no message at all, on both lockstep topics
        forge_state.publish(GARBAGE)

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in msg.status:
            reports[status.name] = {kv.key: int(kv.value) for kv in status.values}

    def everything_refused() -> bool:
        env_counts = reports.get(ENV_REPORT, {})
        agent_logs = [(logs / f"agent_{a}.log").read_text() for a in ("x", "y")]
        return forged == forgeries and all(env_counts.get(k, 0) >= 1 for k in (
            "unknown_agent", "missing_tag", "bad_tag", "malformed")) and all(
            STATE_REFUSAL.search(log) and GARBAGE_REFUSAL.search(log) and OFF_MAP_REFUSAL.search(log)
            and GREEDY_REFUSAL.search(log) for log in agent_logs)

    # a reliable reader of the states (the run waits for it to listen, and for it when it falls behind)
    node.create_subscription(StepState, STATE_TOPIC, on_state, qos.STEP)
    node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, on_diagnostics, 100)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    deadline, checked = time.monotonic() + GIVE_UP_AFTER, 0.0
    while True:
        executor.spin_once(0.05)
        if time.monotonic() - checked < 0.5:  # keep reading states; look at the logs now and then
            continue
        checked = time.monotonic()
        if checked > deadline or ((logs / "agent_y.log").exists() and everything_refused()
                                  and episodes_done(out) >= 5):
            break
    subprocess.run(["pkill", "-INT", "-f", f"env_node .*{out}"])
    print(json.dumps({"forged": forged, "reports": reports, "refused": everything_refused()}), flush=True)
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main(Path(sys.argv[1]), int(sys.argv[2]))
