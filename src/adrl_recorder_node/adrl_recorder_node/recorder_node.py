"""Records every adrl topic to one MCAP file, like ``ros2 bag record`` in rosbag2's layout.

Subscriptions are raw: messages arrive as CDR bytes and go to the file
unchanged, so recording costs the learners nothing but the DDS fan-out. On
SIGINT/SIGTERM the node drains what is in flight and finishes the file
(summary, statistics, rosbag2 metadata); after SIGKILL the file still holds
every chunk flushed up to then (``adrl repair`` rebuilds its summary).
"""

from __future__ import annotations

import json
import os
import time
from typing import Any

from adrl_ros.environment import ensure_ros_environment

ensure_ros_environment()

import rclpy  # noqa: E402
from adrl_ros.executors import spinning  # noqa: E402
from adrl_ros.lifecycle import StopRequest  # noqa: E402
from adrl_ros.params import declare_config  # noqa: E402
from adrl_ros.startup import run_node  # noqa: E402
from adrl_ros.types import message_class  # noqa: E402
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402

from adrl.continuous.tasks import CONTINUOUS_TASKS  # noqa: E402
from adrl.errors import AdrlError  # noqa: E402
from adrl.json_files import dumps  # noqa: E402
from adrl.logs.recorder import McapRecorder  # noqa: E402
from adrl.logs.sinks import add_run_topics  # noqa: E402
from adrl.messages import PlaneWire, Wire  # noqa: E402
from adrl.names import RECORDED_TOPICS, RUN_CONFIG_TOPIC  # noqa: E402
from adrl.runtime.node_configs import RECORDER_RANGES, RecorderNodeConfig  # noqa: E402
from adrl_ros import qos  # noqa: E402

DRAIN_IDLE_WAITS = 6
RECORDER_NICENESS = 19


class RecorderNode(Node):
    """One raw subscription per recorded topic, all written to one McapRecorder."""

    def __init__(self) -> None:
        super().__init__("adrl_recorder")
        self.config = declare_config(self, RecorderNodeConfig, RECORDER_RANGES)
        try:
            run_config = json.loads(self.config.run_config)
        except json.JSONDecodeError as err:
            raise AdrlError(f"run_config is not JSON: {err}") from err
        self.recorder = McapRecorder(self.config.output, flush_period=self.config.flush_period)
        self.recorder.add_run_metadata(run_config, self.config.seed)
        self.messages = 0
        types = (PlaneWire() if self.config.task in CONTINUOUS_TASKS else Wire()).topic_types
        add_run_topics(self.recorder, types)
        for topic, spec in RECORDED_TOPICS.items():
            self.create_subscription(message_class(types.get(topic, spec.type)), topic, self._writer_for(topic),
                                     qos.profile_of(spec), raw=True)
        now = time.time_ns()
        payload = dumps({"config": run_config, "seed": self.config.seed}, sort_keys=True)
        self.recorder.write(RUN_CONFIG_TOPIC, Wire().run_config(payload), now, now)
        self.create_timer(self.config.flush_period, self.flush_callback)
        self.get_logger().info(f"recording {len(RECORDED_TOPICS) + 1} topics to {self.config.output}")

    def _writer_for(self, topic: str) -> Any:
        def message_callback(data: bytes, info: dict[str, int]) -> None:
            self.recorder.write(topic, data, info.get("received_timestamp") or time.time_ns(),
                                info.get("source_timestamp") or None)
            self.messages += 1

        return message_callback

    def flush_callback(self) -> None:
        self.recorder.maybe_flush()

    def finish(self) -> dict[str, int]:
        return self.recorder.close()


def record(node: RecorderNode, stop: StopRequest) -> int:
    # a wait-set executor: the drain below counts spin_once calls that took nothing, and a
    # niced recorder gains nothing from a faster dispatch
    with spinning(node, SingleThreadedExecutor()) as executor:
        try:
            while not stop.requested and rclpy.ok():
                executor.spin_once(timeout_sec=0.1)
            # drain: keep taking messages until several waits in a row found nothing (counted in waits,
            # not wall time, so a recorder starved of CPU still empties its queue)
            idle_waits = 0
            while rclpy.ok() and idle_waits < DRAIN_IDLE_WAITS:
                before = node.messages
                executor.spin_once(timeout_sec=0.05)
                idle_waits = idle_waits + 1 if node.messages == before else 0
        except ExternalShutdownException:
            pass
    return 0


def close(node: RecorderNode) -> None:
    counts = node.finish()
    print(f"recorded {sum(counts.values())} messages to {node.config.output}", flush=True)


def main(args: list[str] | None = None) -> None:
    # a lower CPU priority: the recorder catches up in the learners' idle time (keep-all QoS
    # holds what it has not taken yet) instead of competing with them on a small machine
    os.nice(RECORDER_NICENESS)
    run_node("adrl_recorder", lambda stop: RecorderNode(), record, args, close=close)


if __name__ == "__main__":
    main()
