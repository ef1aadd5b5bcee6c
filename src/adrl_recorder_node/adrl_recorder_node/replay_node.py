"""Plays an adrl MCAP file back on its topics with the original relative timing.

Like ``ros2 bag play``: a rate factor, a topic filter, looping and a start
offset. Messages are published as the recorded CDR bytes, so any node (a
viewer, an agent in observe mode) receives exactly what was recorded.
"""

from __future__ import annotations

import time
from typing import Any

from adrl_ros.environment import ensure_ros_environment

ensure_ros_environment()

import rclpy  # noqa: E402
from rclpy.executors import ExternalShutdownException  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from rclpy.node import Node  # noqa: E402

from adrl.errors import AdrlError  # noqa: E402
from adrl.logs.reader import iter_raw, read_info  # noqa: E402
from adrl.names import RECORDED_TOPICS  # noqa: E402
from adrl.runtime.node_configs import REPLAY_RANGES, ReplayNodeConfig  # noqa: E402
from adrl_ros import qos  # noqa: E402
from adrl_ros.params import declare_config  # noqa: E402
from adrl_ros.types import message_class  # noqa: E402


class ReplayNode(Node):
    """One publisher per recorded topic; ``play`` sends the file once."""

    def __init__(self) -> None:
        super().__init__("adrl_replay")
        self.config = declare_config(self, ReplayNodeConfig, REPLAY_RANGES)
        info = read_info(self.config.input)
        wanted = {t for t in self.config.topics if t}
        unknown = wanted - set(info.topics)
        if unknown:
            raise AdrlError(f"topics {sorted(unknown)} are not in {self.config.input}; it has {sorted(info.topics)}")
        self.topics = wanted or set(info.topics)
        self.publishers_by_topic: dict[str, Any] = {}
        for topic in sorted(self.topics):
            type_name = info.topics[topic][0]
            latched = RECORDED_TOPICS.get(topic, ("", "volatile"))[1] == "transient_local"
            self.publishers_by_topic[topic] = self.create_publisher(
                message_class(type_name), topic, qos.LATCHED if latched else qos.STEP)
        self.start_ns = info.start_ns
        self.sent = 0

    def play(self) -> None:
        offset_ns = int(self.config.start_offset * 1e9)
        started = time.monotonic()
        for topic, _, log_time, _, data in iter_raw(self.config.input, self.topics):
            since_start = log_time - self.start_ns - offset_ns
            if since_start < 0:
                continue
            delay = since_start / 1e9 / self.config.rate - (time.monotonic() - started)
            if delay > 0:
                time.sleep(delay)
            self.publishers_by_topic[topic].publish(data)
            self.sent += 1
        for publisher in self.publishers_by_topic.values():  # deliver the tail before leaving
            publisher.wait_for_all_acked(Duration(seconds=2.0))


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    status = 0
    node = None
    try:
        node = ReplayNode()
        time.sleep(0.5)  # let subscribers discover the publishers
        while True:
            node.play()
            print(f"replayed {node.sent} messages from {node.config.input}", flush=True)
            if not node.config.loop:
                break
    except AdrlError as err:
        print(f"adrl_replay: error: {err}", flush=True)
        status = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        status = 130
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    raise SystemExit(status)


if __name__ == "__main__":
    main()
