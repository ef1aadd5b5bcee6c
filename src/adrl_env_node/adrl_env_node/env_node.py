"""The environment node: owns the world, runs the lockstep step protocol over topics.

A thin adapter over the environment's side of the step protocol (``adrl.protocol.env_side``, and
``env_policy`` for resends, disagreements and silences): callbacks parse messages, call the protocol
and publish its results (publishing.py); the start and the silences are watched in watching.py.
"""

from __future__ import annotations

import signal
import time
from collections import Counter
from pathlib import Path

from adrl_ros.environment import ensure_ros_environment

ensure_ros_environment()

from adrl_ros.diagnostics import RejectionCounter  # noqa: E402
from adrl_ros.lifecycle import StopRequest  # noqa: E402
from adrl_ros.params import declare_config  # noqa: E402
from adrl_ros.run_log import RunLog  # noqa: E402
from adrl_ros.startup import run_node  # noqa: E402
from adrl_ros.types import message_class  # noqa: E402
from rclpy.node import Node  # noqa: E402

from adrl.auth import ENV, read_keys  # noqa: E402
from adrl.continuous.plane_task import PlaneTask  # noqa: E402
from adrl.errors import ProtocolError  # noqa: E402
from adrl.experiments.tensorboard import RunTracker  # noqa: E402
from adrl.maps import resolve_map  # noqa: E402
from adrl.names import ACTION_TOPIC, EPISODES_FILE, REGISTER_SERVICE  # noqa: E402
from adrl.protocol.env_policy import EnvPolicy  # noqa: E402
from adrl.protocol.env_side import EnvProtocol, RejectedInput, StepResult  # noqa: E402
from adrl.protocol.events import events_from_environment  # noqa: E402
from adrl.runtime.node_configs import ENV_RANGES, EnvNodeConfig  # noqa: E402
from adrl.runtime.node_worlds import node_world  # noqa: E402
from adrl.runtime.report import EpisodeTable, RunSummary, iter_episode_table, summary_window  # noqa: E402
from adrl.runtime.step_timeline import StepTimeline, now  # noqa: E402
from adrl.views import RunViews  # noqa: E402
from adrl.worlds.greedy import greedy_due  # noqa: E402
from adrl_env_node.checkpointing import EnvCheckpoints, EnvSnapshot  # noqa: E402
from adrl_env_node.outputs import run  # noqa: E402
from adrl_env_node.publishing import Publishing  # noqa: E402
from adrl_env_node.registration import Team  # noqa: E402
from adrl_env_node.watching import Watching  # noqa: E402
from adrl_interfaces.srv import Register  # noqa: E402
from adrl_ros import qos  # noqa: E402


class EnvNode(Publishing, Watching, Node):
    """Publishes states, collects every agent's answer, steps, publishes transitions and summaries."""

    def __init__(self, stop: StopRequest | None = None) -> None:
        super().__init__("adrl_env")
        self.stop = stop
        self.config = declare_config(self, EnvNodeConfig, ENV_RANGES)
        self.tile_map = resolve_map(self.config.map)
        self.keys = read_keys(self.config.key_file, ENV) if self.config.key_file else None
        """The environment's keys (None: a run without keys, which takes untagged answers)."""
        self.checkpoints = EnvCheckpoints(self.config, self.keys)
        resumed = self.checkpoints.resumed()
        world = node_world(self.config, self.tile_map, resumed.environment if resumed is not None else None)
        env = world.environment
        self.protocol = EnvProtocol(env, self.config.agent_ids, self.config.episodes, lambda episode: greedy_due(
            episode, self.config.episodes, self.config.greedy_every), events_from_environment("env"))
        if resumed is not None:
            self.protocol.resume(resumed.observation)
        self.table = EpisodeTable(self.config.output_dir, resumed.episodes if resumed is not None else 0)
        self.wire = world.wire
        self.rejections = RejectionCounter(self, lambda: self.wire.stamp_ns)
        self.team = Team(self.config, self.tile_map, self.keys, self.rejections, self.get_logger(),
                         world.task.frame if isinstance(world.task, PlaneTask) else ())
        self.policy = EnvPolicy(self.protocol, self.config.resend_period, self.config.peer_timeout,
                                self.config.step_timeout)
        self.started = False
        self.done = False
        self._last_sent: bytes | None = None
        self.views = RunViews(self.wire, self.tile_map, world.task, self.config.agent_ids, self.config.slip > 0,
                              world.frame)
        self.made: Counter[str] = Counter(resumed.made if resumed is not None else {})
        """Messages of the run per topic, sent or not (what the recording must hold, docs/design.md)."""
        self.sent: Counter[str] = Counter(resumed.sent if resumed is not None else {})
        """Those of them published on the wire (per-step records go only to listeners)."""
        self.summary = RunSummary(summary_window(self.config.episodes), iter_episode_table(
            Path(self.config.output_dir) / EPISODES_FILE, resumed.episodes) if resumed is not None else ())
        """The finished episodes' summary (their rows are in episodes.csv, not in memory)."""
        self.tracker: RunTracker | None = None
        """The run's TensorBoard event file (config.tensorboard), opened once the team is in: its learners name it."""
        self.failure: str | None = None
        """Why the run cannot go on (set with ``done``), when it stops before its last episode."""
        self.silent_exit = False
        """An agent was silent beyond step_timeout: the run ends for the launcher to restart it."""
        signal.signal(signal.SIGUSR1, lambda signum, frame: self.checkpoints.stop_soon())
        self.log = RunLog.open(self, self.wire, self.config, resumed.recorded if resumed is not None else None)
        self.timeline = StepTimeline.from_environment("env")

        self._make_publishers()
        self._check_listeners()
        self.create_subscription(message_class(self.wire.ANSWER), ACTION_TOPIC, self.action_callback, qos.STEP, raw=True)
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
        result = self._offer(raw)
        if result is None:
            return
        checkpoint, stopping = self.checkpoints.at_end(result.finished, result.observation is not None)
        if checkpoint:  # the boundary: the episode closed, the next state built but not sent
            self._checkpoint(result)
        if stopping:
            self.done, self.failure = True, f"stopped at the checkpoint after {self.summary.episodes} episodes"
            return
        self._publish_result(result, checkpoint)

    def _offer(self, raw: bytes) -> StepResult | None:
        """The answer checked (its tag too) and offered to the protocol; refusals are counted (a disagreement
        stops the run); the step's result once every agent has answered."""
        before, arrived = self.protocol.observation, now() if self.timeline is not None else 0
        try:
            agent_id, episode, step, action, items = self.wire.answer_fields(raw)
            if self.timeline is not None:
                self.timeline.answered(agent_id, episode, step, arrived)
            if self._forged(agent_id, episode, step, raw):
                return None
            self._heard_from(agent_id)
            return self.protocol.offer(agent_id, episode, step, action, items)
        except RejectedInput as err:
            self.rejections.reject(err.reason, str(err))
            failure = self.policy.disagreement(err, before)
            if failure is not None:
                self._fail(failure)
        except ProtocolError as err:
            self.rejections.reject("malformed", f"ActionComponent: {err}")
        finally:
            for dropped in self.protocol.take_dropped():
                self.rejections.reject(dropped.reason, str(dropped))
        return None

    def _checkpoint(self, result: StepResult) -> None:
        self._finish_episode(result.finished)  # type: ignore[arg-type]
        self.checkpoints.save(EnvSnapshot(self.protocol.env, result.observation, self.summary.episodes,
                                          dict(self.made), dict(self.sent), self.log.recorded() if self.log else None))

    def _publish_result(self, result: StepResult, checkpointed: bool) -> None:
        if result.intended is not None:
            self.views.aimed(result.intended)  # the next state's frames show where the joint action aimed
        if result.observation is not None:
            self._send_state(result.observation, result.joint)
        if result.joint is not None and result.before is not None and result.observation is not None:
            self._publish_transition(result.before, result.joint, result.observation, result.distance,
                                     result.intended)
        if result.finished is not None and not checkpointed:
            self._finish_episode(result.finished)
        if result.observation is None:
            self.done = True
            self.get_logger().info("all episodes done")

    def watchdog_callback(self) -> None:
        """Start once every agent is in; resend the last request when a reply is overdue."""
        if self.done:
            return
        self._check_listeners()
        if not self.started:
            self._start_when_ready()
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


def main(args: list[str] | None = None) -> None:
    run_node("adrl_env", EnvNode, run, args)


if __name__ == "__main__":
    main()
