"""The environment node's publishing: its publishers, what is packed for whom, what is counted and recorded.

A mixin of ``EnvNode`` (env_node.py): the node's callbacks decide what goes out, these methods send it
(sent when someone listens, always recorded and counted: docs/design.md, "Frames and the clock").
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from adrl_ros.backpressure import publish_patiently
from adrl_ros.types import message_class
from nav_msgs.msg import OccupancyGrid
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from adrl.geometry import State
from adrl.json_files import write_json
from adrl.names import (
    CLOCK_TOPIC,
    EPISODE_TOPIC,
    JOINT_ACTION_TOPIC,
    LAST_PATH_FILE,
    MAP_TOPIC,
    PATH_TOPIC,
    RECORDED_TOPICS,
    RUN_END_TOPIC,
    STATE_TOPIC,
    TF_STATIC_TOPIC,
    TF_TOPIC,
)
from adrl.protocol.env_side import Phase
from adrl.runtime.step_timeline import now
from adrl.worlds.environment import EpisodeMetrics, StateObservation
from adrl.worlds.tasks import JointAction
from adrl_interfaces.msg import EpisodeSummary
from adrl_ros import qos

PROGRESS_PERIOD = 1.0
"""Seconds between the progress lines of the environment's log: the first and the last episode and one a
second between (every episode's figures are in episodes.csv; a line each is a write at each episode's
first step, and hundreds of lines a second for the launcher to read)."""


class Publishing:
    """The publishing half of ``EnvNode`` (its attributes are the node's)."""

    def _make_publishers(self: Any) -> None:
        self.state_pub = self.create_publisher(message_class(self.wire.STATE), STATE_TOPIC, qos.STEP)
        self.joint_pub = self.create_publisher(message_class(self.wire.TRANSITION), JOINT_ACTION_TOPIC, qos.STEP)
        self.episode_pub = self.create_publisher(EpisodeSummary, EPISODE_TOPIC, qos.STEP)
        self.map_pub = self.create_publisher(OccupancyGrid, MAP_TOPIC, qos.LATCHED)
        self.run_end_pub = self.create_publisher(EpisodeSummary, RUN_END_TOPIC, qos.LATCHED)
        self.path_pub = self.create_publisher(MarkerArray, PATH_TOPIC, qos.STEP)
        self.view_pubs = {TF_TOPIC: self.create_publisher(TFMessage, TF_TOPIC, qos.STEP),
                          CLOCK_TOPIC: self.create_publisher(Clock, CLOCK_TOPIC, qos.STEP),
                          TF_STATIC_TOPIC: self.create_publisher(
                              TFMessage, TF_STATIC_TOPIC, qos.profile_of(RECORDED_TOPICS[TF_STATIC_TOPIC])),
                          MAP_TOPIC: self.map_pub}
        self._optional_pubs = (self.joint_pub, self.path_pub, self.view_pubs[TF_TOPIC], self.view_pubs[CLOCK_TOPIC])
        self._topics = {p: p.topic_name for p in (self.state_pub, self.episode_pub, *self._optional_pubs,
                                                  *self.view_pubs.values())}
        """Each publisher's topic, looked up once (``topic_name`` asks rcl every time, at every message)."""

    def _check_listeners(self: Any) -> None:
        """Whether anyone reads the per-step records (asked 10 times a second, not at every message), and so
        whether to pack them at all: read or recorded (a viewer that joins gets them from its next step)."""
        self._listened = {p.topic_name: p.get_subscription_count() > 0 for p in self._optional_pubs}
        self._wanted = {topic: read or self.log is not None for topic, read in self._listened.items()}

    def _send_state(self: Any, obs: StateObservation, previous: JointAction | None) -> None:
        """A new step: the state goes out first, then its clock and frames (sent when someone listens, always
        recorded) while the agents think."""
        started = now() if self.timeline is not None else 0
        self.views.begin(obs)
        self._send(self.wire.state(obs, previous, self.config.agent_ids, self.team.state_keys()))
        if self.timeline is not None:
            self.timeline.sent(obs.episode, obs.step, started)
        self.policy.asked(time.monotonic())  # after the send: a reader holding it back is no agent's silence
        if self._wanted[TF_TOPIC] or self._wanted[CLOCK_TOPIC]:
            for topic, raw in self.views.frames(obs, previous):
                self._publish_if_listened(self.view_pubs[topic], raw)

    def _finish_episode(self: Any, metrics: EpisodeMetrics) -> None:
        self.table.append(metrics)
        self.summary.add(metrics)
        if self.tracker is not None:
            self.tracker.episode(metrics.as_row())
        last = metrics.episode + 1 == self.config.episodes
        if self.config.output_dir and last:
            path = self.views.path_of(metrics.episode)
            write_json(Path(self.config.output_dir) / LAST_PATH_FILE, [list(p) for p in path], indent=None)
        summary = self.wire.episode_summary(metrics)
        self._publish(self.episode_pub, summary)
        if last:  # not recorded: the recording's last EpisodeSummary is the same message
            publish_patiently(self.run_end_pub, summary, self.stop, self.get_logger())
        if self._wanted[PATH_TOPIC]:
            self._publish_if_listened(self.path_pub, self.views.episode_end(metrics)[1])
        if metrics.episode + 1 == self.config.episodes or time.monotonic() - self._printed_at >= PROGRESS_PERIOD:
            self._printed_at = time.monotonic()
            print(f"episode {metrics.episode + 1}/{self.config.episodes} path_length={metrics.path_length:.2f} "
                  f"decisions={metrics.decisions} sample_complexity={metrics.sample_complexity} "
                  f"new_actions={metrics.new_actions} truncated={metrics.truncated}", flush=True)

    def _send(self: Any, raw: bytes) -> None:
        """Publish StepState bytes (kept for a resend)."""
        self._last_sent = raw
        self.policy.sent(time.monotonic())
        self._publish(self.state_pub, raw)

    def _publish_transition(self: Any, before: StateObservation, joint: JointAction, after: StateObservation,
                            distance: float, intended: State) -> None:
        """The transition record (with where the joint action aimed): published only when someone listens,
        always recorded."""
        if self._wanted[JOINT_ACTION_TOPIC]:
            self._publish_if_listened(self.joint_pub, self.wire.transition(before, joint, after, distance, intended))

    def _publish_if_listened(self: Any, publisher: Any, raw: bytes) -> None:
        """Per-step records nobody may be reading: sent only to listeners, always recorded (and counted)."""
        self._publish(publisher, raw, send=self._listened[self._topics[publisher]])

    def _publish(self: Any, publisher: Any, raw: bytes, send: bool = True) -> None:
        """Publish (unless not ``send``), count and record message bytes (adrl.messages)."""
        topic = self._topics[publisher]
        if send:
            publish_patiently(publisher, raw, self.stop, self.get_logger())
            self.sent[topic] += 1
        self.made[topic] += 1
        if self.log is not None:
            self.log.record_raw(topic, raw)

    def wait_for_delivery(self: Any, timeout: float) -> None:
        """Let slow readers (a recorder) acknowledge everything before the publishers go away; one deadline
        for all: a reader that died is still matched until its lease runs out, and must not hold the exit up."""
        deadline = time.monotonic() + timeout
        for publisher in (self.state_pub, self.joint_pub, self.episode_pub, self.run_end_pub, self.path_pub,
                          *self.view_pubs.values()):
            left = deadline - time.monotonic()
            if left <= 0 or not publisher.wait_for_all_acked(Duration(seconds=left)):
                log = self.get_logger().warning if self.protocol.phase == Phase.DONE else self.get_logger().info
                log(f"readers of {publisher.topic_name} did not acknowledge everything within {timeout} s")
                return
