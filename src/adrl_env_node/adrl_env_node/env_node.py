"""The environment node: owns the world, runs the lockstep step protocol over topics.

A thin adapter over ``adrl.protocol.env_side.EnvProtocol``: callbacks turn
messages into protocol calls and protocol results into messages.
"""

from __future__ import annotations

import signal
import time
from collections import Counter
from pathlib import Path
from typing import Any

from adrl_ros.environment import ensure_ros_environment

ensure_ros_environment()

import rclpy  # noqa: E402
from adrl_ros.backpressure import publish_patiently  # noqa: E402
from adrl_ros.diagnostics import RejectionCounter  # noqa: E402
from adrl_ros.executors import spinning  # noqa: E402
from adrl_ros.lifecycle import CONTEXT_SHUT_DOWN, STOPPED_EXIT_CODE, StopRequest  # noqa: E402
from adrl_ros.params import declare_config  # noqa: E402
from adrl_ros.run_log import RunLog  # noqa: E402
from adrl_ros.startup import TEARDOWN_LIMIT, leave_after, run_node  # noqa: E402
from nav_msgs.msg import OccupancyGrid  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from rclpy.executors import ExternalShutdownException  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from adrl.auth import agent_keys, answer_tag_problem, read_secret  # noqa: E402
from adrl.errors import ProtocolError  # noqa: E402
from adrl.json_files import write_json  # noqa: E402
from adrl.learners.registry import build_environment  # noqa: E402
from adrl.maps import resolve_map  # noqa: E402
from adrl.messages import Wire  # noqa: E402
from adrl.names import (  # noqa: E402
    ACTION_TOPIC,
    CLOCK_TOPIC,
    EPISODE_TOPIC,
    JOINT_ACTION_TOPIC,
    LAST_PATH_FILE,
    MAP_TOPIC,
    PATH_TOPIC,
    RECORDED_TOPICS,
    REGISTER_SERVICE,
    RUN_END_TOPIC,
    SILENT_EXIT_CODE,
    SILENT_FILE,
    STATE_TOPIC,
    TF_STATIC_TOPIC,
    TF_TOPIC,
)
from adrl.protocol.env_policy import EnvPolicy  # noqa: E402
from adrl.protocol.env_side import EnvProtocol, Phase, RejectedInput  # noqa: E402
from adrl.runtime.node_configs import ENV_RANGES, EnvNodeConfig  # noqa: E402
from adrl.runtime.report import EpisodeTable  # noqa: E402
from adrl.runtime.step_timeline import StepTimeline, now  # noqa: E402
from adrl.views import RunViews  # noqa: E402
from adrl.worlds.environment import EpisodeMetrics, StateObservation  # noqa: E402
from adrl.worlds.greedy import greedy_due  # noqa: E402
from adrl.worlds.tasks import JointAction, Task  # noqa: E402
from adrl_env_node.checkpointing import EnvCheckpoints, EnvSnapshot  # noqa: E402
from adrl_env_node.outputs import close_outputs  # noqa: E402
from adrl_env_node.registration import Team  # noqa: E402
from adrl_interfaces.msg import ActionComponent, EpisodeSummary, StepState, Transition  # noqa: E402
from adrl_interfaces.srv import Register  # noqa: E402
from adrl_ros import qos  # noqa: E402

PROGRESS_PERIOD = 1.0
"""Seconds between the progress lines of the environment's log: the first and the last episode and one a
second between (every episode's figures are in episodes.csv; a line each is a write at each episode's
first step, and hundreds of lines a second for the launcher to read)."""


class EnvNode(Node):
    """Publishes states, collects every agent's answer, steps, publishes transitions and summaries."""

    def __init__(self, stop: StopRequest | None = None) -> None:
        super().__init__("adrl_env")
        self.stop = stop
        self.config = declare_config(self, EnvNodeConfig, ENV_RANGES)
        self.tile_map = resolve_map(self.config.map)
        task = Task(self.config.task, self.tile_map.goal, len(self.config.agent_ids))  # type: ignore[arg-type]
        self.checkpoints = EnvCheckpoints(self.config)
        resumed, earlier = self.checkpoints.resumed() or (None, [])
        env = resumed.environment if resumed is not None else build_environment(
            self.tile_map, task, self.config.max_decisions, self.config.engine)
        self.protocol = EnvProtocol(env, self.config.agent_ids, self.config.episodes, lambda episode: greedy_due(
            episode, self.config.episodes, self.config.greedy_every))
        if resumed is not None:
            self.protocol.resume(resumed.observation)
        self.table = EpisodeTable(self.config.output_dir, earlier)
        self.wire = Wire()
        self.rejections = RejectionCounter(self, lambda: self.wire.stamp_ns)
        self.keys = agent_keys(read_secret(self.config.secret_file), self.config.agent_ids) \
            if self.config.secret_file else None
        """Each agent's key (None: the run has no secret and takes untagged answers)."""
        self.team = Team(self.config, self.tile_map, self.keys, self.rejections, self.get_logger())
        self.policy = EnvPolicy(self.protocol, self.config.resend_period, self.config.peer_timeout,
                                self.config.step_timeout)
        self.started = False
        self.done = False
        self._last_sent: bytes | None = None
        self.views = RunViews(self.wire, self.tile_map, task, self.config.agent_ids)
        self.made: Counter[str] = Counter(resumed.made if resumed is not None else {})
        """Messages of the run per topic, sent or not (what the recording must hold, docs/design.md)."""
        self.sent: Counter[str] = Counter(resumed.sent if resumed is not None else {})
        """Those of them published on the wire (per-step records go only to listeners)."""
        self.finished: list[EpisodeMetrics] = earlier
        self.failure: str | None = None
        """Why the run cannot go on (set with ``done``), when it stops before its last episode."""
        self.silent_exit = False
        """An agent was silent beyond step_timeout: the run ends for the launcher to restart it."""
        signal.signal(signal.SIGUSR1, lambda signum, frame: self.checkpoints.stop_soon())
        self.log = RunLog.open(self, self.wire, self.config, resumed.recorded if resumed is not None else None)
        self.timeline = StepTimeline.from_environment("env")

        self.state_pub = self.create_publisher(StepState, STATE_TOPIC, qos.STEP)
        self.joint_pub = self.create_publisher(Transition, JOINT_ACTION_TOPIC, qos.STEP)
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
        self._check_listeners()
        self.create_subscription(ActionComponent, ACTION_TOPIC, self.action_callback, qos.STEP, raw=True)
        self.create_service(Register, REGISTER_SERVICE, self.team.register)
        self.create_timer(min(0.1, self.config.resend_period / 2), self.watchdog_callback)
        self._created = time.monotonic()
        self._printed_at = 0.0
        for topic, raw in self.views.latched():
            if resumed is not None:  # going on from a checkpoint: counted and recorded already
                self.view_pubs[topic].publish(raw)
            else:
                self._publish(self.view_pubs[topic], raw)
        self.get_logger().info(
            f"{self.config.task} on {self.tile_map.name}: waiting for agents {list(self.config.agent_ids)}"
        )

    # --- callbacks -------------------------------------------------------------------

    def action_callback(self, raw: bytes) -> None:
        """One agent's answer; the next state goes out first, the bookkeeping after it."""
        before, arrived = self.protocol.observation, now() if self.timeline is not None else 0
        try:
            agent_id, episode, step, action, items = self.wire.answer_fields(raw)
            if self.timeline is not None:
                self.timeline.answered(agent_id, episode, step, arrived)
            if self.keys is not None and agent_id in self.keys:
                problem = answer_tag_problem(self.keys[agent_id], raw)
                if problem is not None:
                    self.rejections.reject(problem, f"an answer under agent id {agent_id!r} for episode "
                                           f"{episode} step {step} without its key's tag")
                    return
            self._heard_from(agent_id)
            result = self.protocol.offer(agent_id, episode, step, action, items)
        except RejectedInput as err:
            self.rejections.reject(err.reason, str(err))
            failure = self.policy.disagreement(err, before)
            if failure is not None:
                self._fail(failure)
            return
        except ProtocolError as err:
            self.rejections.reject("malformed", f"ActionComponent: {err}")
            return
        finally:
            for dropped in self.protocol.take_dropped():
                self.rejections.reject(dropped.reason, str(dropped))
        if result is None:
            return
        checkpoint, stopping = self.checkpoints.at_end(result.finished, result.observation is not None)
        if checkpoint:  # the boundary: the episode closed, the next state built but not sent
            self._finish_episode(result.finished)  # type: ignore[arg-type]
            self.checkpoints.save(EnvSnapshot(self.protocol.env, result.observation, len(self.finished),
                                              dict(self.made), dict(self.sent),
                                              self.log.recorded() if self.log else None))
        if stopping:
            self.done, self.failure = True, f"stopped at the checkpoint after {len(self.finished)} episodes"
            return
        if result.observation is not None:
            self._send_state(result.observation, result.joint)
        if result.joint is not None and result.before is not None and result.observation is not None:
            self._publish_transition(result.before, result.joint, result.observation, result.distance)
        if result.finished is not None and not checkpoint:
            self._finish_episode(result.finished)
        if result.observation is None:
            self.done = True
            self.get_logger().info("all episodes done")

    def _heard_from(self, agent_id: str) -> None:
        """An agent spoke: if it had been silent long enough to notice, say for how long (log, launcher, /diagnostics)."""
        if agent_id not in self.team.registered:
            return
        heard = self.policy.heard(agent_id, self.team.hosts[agent_id], time.monotonic())
        if heard is not None:
            notice, self.rejections.notes[f"silence of agent {agent_id}"] = heard
            self.get_logger().warning(notice)
            print(f"adrl_env: {notice}", flush=True)
            self.rejections.publish()

    def _check_silence(self) -> None:
        """Stop the run when an agent the current state waits for is silent beyond peer_timeout."""
        stop = self.policy.silence_stop(self.team.hosts, time.monotonic())
        if stop is not None:
            self.silent_exit = stop.restartable
            if stop.restartable and self.config.output_dir:
                write_json(Path(self.config.output_dir) / SILENT_FILE,
                           {"agent": stop.agent_id, "host": stop.host, "silent": round(stop.silent, 1)}, indent=None)
            self._fail(stop.failure)

    def _fail(self, failure: str) -> None:
        """The run cannot go on (a disagreement, a silence): say why in one line, and stop."""
        self.failure = failure
        self.get_logger().error(self.failure)
        print(f"adrl_env: error: {self.failure}", flush=True)
        self.done = True

    def _check_listeners(self) -> None:
        """Whether anyone reads the per-step records (asked 10 times a second, not at every message), and so
        whether to pack them at all: read or recorded (a viewer that joins gets them from its next step)."""
        self._listened = {p.topic_name: p.get_subscription_count() > 0 for p in self._optional_pubs}
        self._wanted = {topic: read or self.log is not None for topic, read in self._listened.items()}

    def watchdog_callback(self) -> None:
        """Start once every agent is in; resend the last request when a reply is overdue."""
        if self.done:
            return
        self._check_listeners()
        if not self.started:
            if self.team.complete() and self._agents_subscribed():
                self.started = True  # the first state, or the one a checkpoint left to send
                self._send_state(self.protocol.observation or self.protocol.start(), None)
            elif time.monotonic() - self._created > self.config.start_timeout:
                missing = [a for a in self.config.agent_ids if a not in self.team.registered]
                self.get_logger().error(
                    f"the run did not start within {self.config.start_timeout} s: unregistered agents {missing}, "
                    f"{self.state_pub.get_subscription_count()} of {len(self.config.agent_ids)} agents + "
                    f"{self.config.extra_subscribers} extra subscribers listening on {STATE_TOPIC}")
                self.failure = "the team did not assemble in time"
                self.done = True
            return
        self._check_silence()
        if self.done:
            return
        if self._last_sent is not None and self.policy.resend_due(time.monotonic()):
            self.get_logger().warning(f"no reply in {self.config.resend_period} s, resending: {self.protocol.expected()}")
            self._send(self._last_sent)
        self.rejections.publish_if_changed()
        if self.log is not None:
            self.log.flush_if_due()

    # --- helpers ---------------------------------------------------------------------

    def _agents_subscribed(self) -> bool:
        n = len(self.config.agent_ids)
        listeners = n + self.config.extra_subscribers
        return self.state_pub.get_subscription_count() >= listeners and self.count_publishers(ACTION_TOPIC) >= n

    def _send_state(self, obs: StateObservation, previous: JointAction | None) -> None:
        """A new step: the state goes out first, then its clock and frames (sent when someone listens, always
        recorded) while the agents think."""
        started = now() if self.timeline is not None else 0
        self.views.begin(obs)
        self._send(self.wire.state(obs, previous, self.config.agent_ids))
        if self.timeline is not None:
            self.timeline.sent(obs.episode, obs.step, started)
        self.policy.asked(time.monotonic())  # after the send: a reader holding it back is no agent's silence
        if self._wanted[TF_TOPIC] or self._wanted[CLOCK_TOPIC]:
            for topic, raw in self.views.frames(obs, previous):
                self._publish_if_listened(self.view_pubs[topic], raw)

    def _finish_episode(self, metrics: EpisodeMetrics) -> None:
        self.table.append(metrics)
        self.finished.append(metrics)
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

    def _send(self, raw: bytes) -> None:
        """Publish StepState bytes (kept for a resend)."""
        self._last_sent = raw
        self.policy.sent(time.monotonic())
        self._publish(self.state_pub, raw)

    def _publish_transition(self, before: StateObservation, joint: JointAction, after: StateObservation, distance: float) -> None:
        """The transition record: published only when someone listens, always recorded."""
        if self._wanted[JOINT_ACTION_TOPIC]:
            self._publish_if_listened(self.joint_pub, self.wire.transition(before, joint, after, distance))

    def _publish_if_listened(self, publisher: Any, raw: bytes) -> None:
        """Per-step records nobody may be reading: sent only to listeners, always recorded (and counted)."""
        self._publish(publisher, raw, send=self._listened[self._topics[publisher]])

    def _publish(self, publisher: Any, raw: bytes, send: bool = True) -> None:
        """Publish (unless not ``send``), count and record message bytes (adrl.messages)."""
        topic = self._topics[publisher]
        if send:
            publish_patiently(publisher, raw, self.stop, self.get_logger())
            self.sent[topic] += 1
        self.made[topic] += 1
        if self.log is not None:
            self.log.record_raw(topic, raw)

    def wait_for_delivery(self, timeout: float) -> None:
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


def run(node: EnvNode, stop: StopRequest) -> int:
    """Step until the run is over or a stop is requested; then close the run's files, and only then wait
    a moment for readers' acknowledgements (docs/agent-contract.md, "Stopping")."""
    with spinning(node) as executor:
        try:
            while not node.done and not stop.requested:  # requested: also when the context is shut down
                executor.spin_once(timeout_sec=0.1)
        except ExternalShutdownException:
            stop.reason = stop.reason or CONTEXT_SHUT_DOWN
    completed = node.protocol.phase == Phase.DONE
    close_outputs(node, "completed" if completed else (stop.reason or node.failure or "stopped"))
    stop.ignore_further()
    status = 0 if completed else STOPPED_EXIT_CODE if stop.requested or node.checkpoints.stopped else \
        SILENT_EXIT_CODE if node.silent_exit else 1
    wait = 5.0 if completed else 1.0
    with leave_after(wait + TEARDOWN_LIMIT, "adrl_env", status, "the wait for readers' acknowledgements"):
        if rclpy.ok():  # the outputs are closed: a wait that hangs in rmw loses nothing
            node.wait_for_delivery(timeout=wait)
    return status


def main(args: list[str] | None = None) -> None:
    run_node("adrl_env", EnvNode, run, args)


if __name__ == "__main__":
    main()
