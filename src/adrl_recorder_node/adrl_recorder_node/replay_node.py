"""Plays an adrl MCAP file back on its topics with the original relative timing.

Like ``ros2 bag play``: a rate factor, a topic filter, looping, a start
offset, a delay, a wait for subscribers and a paused start. Messages are
published as the recorded CDR bytes, so any node (a viewer, an agent in observe
mode) receives exactly what was recorded.

No loss to a subscriber that starts with the replay: with
``wait_for_subscribers`` the first message goes out only once the publishers
have matched that many subscriptions, and the lockstep topics are reliable and
keep-all, so a matched reader gets every sample even if its own side of the
match completes a little later.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

from adrl_ros.environment import ensure_ros_environment

ensure_ros_environment()

from adrl_ros.executors import spinning  # noqa: E402
from adrl_ros.lifecycle import STOPPED_EXIT_CODE, StopRequest, wait_until  # noqa: E402
from adrl_ros.params import declare_config  # noqa: E402
from adrl_ros.startup import run_node  # noqa: E402
from adrl_ros.types import message_class  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from rclpy.node import Node  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from adrl.errors import AdrlError  # noqa: E402
from adrl.logs.reader import iter_raw, read_info  # noqa: E402
from adrl.names import RECORDED_TOPICS, REPLAY_RESUME_SERVICE, RecordedTopic  # noqa: E402
from adrl.runtime.node_configs import REPLAY_RANGES, ReplayNodeConfig  # noqa: E402
from adrl_ros import qos  # noqa: E402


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
            spec = RECORDED_TOPICS.get(topic, RecordedTopic(type_name))
            self.publishers_by_topic[topic] = self.create_publisher(message_class(type_name), topic, qos.profile_of(spec))
        self.start_ns = info.start_ns
        self.sent = 0
        self.resume = threading.Event()
        self.create_service(Trigger, REPLAY_RESUME_SERVICE, self._resume_callback)

    def _resume_callback(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = not self.resume.is_set(), "playing"
        self.resume.set()
        return response

    def matched(self) -> int:
        """Subscriptions matched by the replay's publishers, summed over its topics."""
        return sum(p.get_subscription_count() for p in self.publishers_by_topic.values())

    def get_ready(self, stop: StopRequest) -> None:
        """Wait for subscribers, a resume and the delay, as configured; AdrlError when the wait times out."""
        config = self.config
        with spinning(self) as executor:

            def spin_for(seconds: float) -> None:
                executor.spin_once(timeout_sec=seconds)

            if config.wait_for_subscribers:
                wanted = config.wait_for_subscribers
                print(f"waiting for {wanted} subscription(s) on {sorted(self.topics)}", flush=True)
                waited = wait_until(lambda t: spin_for(t) or self.matched() >= wanted, config.wait_timeout, stop)
                if not waited and not stop.requested:
                    raise AdrlError(f"only {self.matched()} of {wanted} subscriptions matched on "
                                    f"{sorted(self.topics)} within wait_timeout={config.wait_timeout} s")
            else:
                wait_until(lambda t: spin_for(t) and False, 0.5, stop)  # a short grace for discovery
            if config.start_paused:
                print(f"paused: press Enter, or call {REPLAY_RESUME_SERVICE} (std_srvs/srv/Trigger), to play",
                      flush=True)
                threading.Thread(target=self._resume_on_enter, daemon=True).start()
                while not self.resume.is_set() and not stop.requested:
                    spin_for(0.1)
            wait_until(lambda t: spin_for(t) and False, config.delay, stop)

    def _resume_on_enter(self) -> None:
        try:
            if sys.stdin is not None and sys.stdin.readline():
                self.resume.set()
        except (OSError, ValueError):  # no usable standard input: the service still resumes
            pass

    def play(self, stop: StopRequest) -> None:
        offset_ns = int(self.config.start_offset * 1e9)
        started = time.monotonic()
        for topic, _, log_time, _, data in iter_raw(self.config.input, self.topics):
            if stop.requested:
                return
            since_start = log_time - self.start_ns - offset_ns
            if since_start < 0:
                continue
            delay = since_start / 1e9 / self.config.rate - (time.monotonic() - started)
            if delay > 0:
                wait_until(lambda t: time.sleep(t) or False, delay, stop)
            self.publishers_by_topic[topic].publish(data)
            self.sent += 1
        self.deliver_tail(stop)

    def deliver_tail(self, stop: StopRequest) -> None:
        """Stay until every matched reader acknowledged everything (keep-all, reliable): a reader that
        is slow, or matched this writer late, still gets the tail; bounded by ack_timeout."""
        deadline = time.monotonic() + self.config.ack_timeout
        for topic, publisher in self.publishers_by_topic.items():
            left = deadline - time.monotonic()
            if not wait_until(lambda t, publisher=publisher: publisher.wait_for_all_acked(Duration(seconds=t)),
                              max(left, 0.0), stop):
                if not stop.requested:
                    print(f"adrl_replay: warning: readers of {topic} did not acknowledge every message within "
                          f"ack_timeout={self.config.ack_timeout} s", flush=True)
                return


def play(node: ReplayNode, stop: StopRequest) -> int:
    node.get_ready(stop)
    while not stop.requested:
        node.play(stop)
        print(f"replayed {node.sent} messages from {node.config.input}", flush=True)
        if not node.config.loop:
            break
    return STOPPED_EXIT_CODE if stop.requested else 0


def main(args: list[str] | None = None) -> None:
    run_node("adrl_replay", lambda stop: ReplayNode(), play, args)


if __name__ == "__main__":
    main()
