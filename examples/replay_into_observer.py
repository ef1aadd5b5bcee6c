#!/usr/bin/env python3
"""Replay a log into a live observer agent.

What it shows: a recorded run (here an in-process box-pushing run, recorded to the same
MCAP layout as a distributed one) is played back with `adrl replay` on its original
topics, and a live ROS 2 node in this script feeds every StepState it hears into adrl's
`observer` learner, which counts the states, episodes and relayed discoveries; the
counts match what the log holds. `--wait-for-subscribers 1` makes the replay wait for
the observer's subscription, so no message is lost to discovery.

Run: .venv/bin/python examples/replay_into_observer.py [--episodes N]   (about 15 s as shipped)
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from adrl_ros.environment import ensure_ros_environment

ensure_ros_environment()

import rclpy  # noqa: E402

import adrl.api as adrl  # noqa: E402
from adrl.learners.config import LearnerConfig  # noqa: E402
from adrl.learners.observer import Observer  # noqa: E402
from adrl.maps import resolve_map  # noqa: E402
from adrl.messages import Wire  # noqa: E402
from adrl.names import STATE_TOPIC  # noqa: E402
from adrl.runtime.launcher import acquire_domain  # noqa: E402
from adrl.worlds.tasks import Task  # noqa: E402
from adrl_interfaces.msg import StepState  # noqa: E402
from adrl_ros import qos  # noqa: E402

LAUNCH_FILE = Path(__file__).resolve().parent.parent / "launch" / "box_pushing.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=30)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run = adrl.launch(LAUNCH_FILE, Path(tmp), in_process=True, episodes=args.episodes, record=True)
        config = run.config
        domain, lock = acquire_domain(None)
        os.environ["ROS_DOMAIN_ID"], os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = str(domain), "LOCALHOST"
        task = Task(config.world.task, resolve_map(config.world.map).goal, len(config.agents))  # type: ignore[arg-type]
        observer, wire = Observer(task, 0, LearnerConfig(), lambda a, b: 0.0, None), Wire()  # type: ignore[arg-type]

        def on_state(raw: bytes) -> None:
            obs, previous = wire.observation(raw, config.agent_ids, task.num_agents)
            if previous is not None:
                observer.learn(previous)
            observer.observe(obs)

        rclpy.init()
        node = rclpy.create_node("live_observer")
        node.create_subscription(StepState, STATE_TOPIC, on_state, qos.STEP, raw=True)
        replay = subprocess.Popen([str(Path(sys.executable).parent / "adrl"), "replay", str(run.recording),
                                   "--topics", STATE_TOPIC, "--rate", "5", "--wait-for-subscribers", "1"],
                                  stdout=subprocess.DEVNULL)
        ended_at = None
        while observer.episodes < args.episodes:  # the replay delivers every state (reliable, keep-all)
            rclpy.spin_once(node, timeout_sec=0.1)
            if replay.poll() not in (None, 0):
                raise SystemExit(f"adrl replay failed with exit code {replay.returncode}")
            if replay.poll() == 0:
                ended_at = ended_at or time.monotonic()
                if time.monotonic() - ended_at > 10:
                    raise SystemExit(f"the replay ended but the observer saw {observer.episodes} episodes")
        node.destroy_node()
        rclpy.shutdown()
        lock and lock.close()
        print(f"the observer saw {observer.episodes} episodes, {sum(observer.visits.values())} states "
              f"({len(observer.visits)} distinct), {observer.joint_actions} joint actions and "
              f"{len(observer.discoveries)} relayed discoveries; the log holds {len(run.episodes)} episodes, "
              f"{run.episodes[-1].new_actions} new actions in the sets at the end")


if __name__ == "__main__":
    main()
