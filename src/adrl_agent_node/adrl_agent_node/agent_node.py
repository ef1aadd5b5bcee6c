"""One learning agent per process: hosts a core learner and speaks the step protocol.

The one callback hands a StepState (raw CDR bytes, see ``adrl.messages``) to the
agent's side of the step protocol (``adrl.protocol.agent_side``): its fast path
(the compiled answer) takes the usual plain state as bytes, anything else is
parsed and offered; the side checks it against what it expects, learns and acts
(or finishes, or answers a greedy rollout) and keeps the reply for a repeat. The
node encodes and publishes the answer and checkpoints where the side says an
episode closes.
"""

from __future__ import annotations

import signal
import time
import uuid

from adrl_ros.environment import ensure_ros_environment

ensure_ros_environment()

import rclpy  # noqa: E402
from adrl_ros.diagnostics import RejectionCounter  # noqa: E402
from adrl_ros.executors import spinning  # noqa: E402
from adrl_ros.lifecycle import STOPPED_EXIT_CODE, StopRequest  # noqa: E402
from adrl_ros.params import declare_config  # noqa: E402
from adrl_ros.startup import Stopped, run_node  # noqa: E402
from rclpy.node import Node  # noqa: E402

from adrl.auth import ORACLE, agent_party, read_keys  # noqa: E402
from adrl.errors import ProtocolError  # noqa: E402
from adrl.learners.config import LEARNER_RANGES, LearnerConfig  # noqa: E402
from adrl.messages import Wire  # noqa: E402
from adrl.protocol.env_side import RejectedInput  # noqa: E402
from adrl.runtime.node_configs import AGENT_RANGES, AgentNodeConfig  # noqa: E402
from adrl.runtime.run_checkpoints import checkpoint_due  # noqa: E402
from adrl.runtime.step_timeline import StepTimeline, now  # noqa: E402
from adrl.worlds.environment import Discovery, StateObservation  # noqa: E402
from adrl_agent_node.joining import Joining  # noqa: E402
from adrl_agent_node.oracle_client import OracleClient  # noqa: E402


class AgentNode(Joining, Node):
    """Registers under its id, then answers every StepState in lockstep."""

    def __init__(self, stop: StopRequest | None = None) -> None:
        super().__init__("adrl_agent")
        self.stop = stop
        self.config = declare_config(self, AgentNodeConfig, AGENT_RANGES)
        self.learner_config = declare_config(self, LearnerConfig, LEARNER_RANGES)
        self.wire = Wire()
        self.rejections = RejectionCounter(self, lambda: self.wire.stamp_ns)
        self.keys = read_keys(self.config.key_file, agent_party(self.config.agent_id)) \
            if self.config.key_file else None
        """This agent's keys: those it shares with the environment and the oracle (adrl/auth/keys.py)."""
        self.key: bytes | None = None
        """The session key, once registered with keys: it tags every answer and checks every state."""
        self.session = uuid.uuid4().hex
        """Names this process to the environment: a repeated registration (its answer was lost) is
        answered again, another process under the same id is refused."""
        self.oracle = OracleClient(f"adrl_agent_{self.config.agent_id}_oracle", self.config.agent_id,
                                   self.keys.with_peer(ORACLE) if self.keys is not None else None,
                                   self.rejections, stop=stop)
        self.done = False
        self.checkpoint_every_end = False
        """After SIGUSR1 (the launcher got SIGTERM): a checkpoint at every episode end, whatever is due."""
        signal.signal(signal.SIGUSR1, lambda signum, frame: setattr(self, "checkpoint_every_end", True))
        self.timeline = StepTimeline.from_environment(f"agent-{self.config.agent_id}")
        self.heard_at: float | None = None
        """When the environment was last heard (any state; None before the first): once the run has started
        it resends at least every resend_period, so a silence beyond peer_timeout means it is gone or cut off.
        Before the first state the environment is waiting for the team (its start_timeout)."""

    # --- callbacks -------------------------------------------------------------------

    def state_callback(self, raw: bytes) -> None:
        """The fast path first (it checks the environment's tag itself); otherwise the tag, then the general
        path. A state without the tag is as if it never came: not even the environment's silence ends."""
        if self.timeline is not None:
            self._arrived = now()
        try:
            side = self.side
            if side.take(raw):
                self.heard_at = time.monotonic()
                if side.fast.ended or side.fast.found() or self.timeline is not None:
                    self._answered_fast()
                else:  # the usual step: its bytes are ready, tag and all
                    side.reply = answer = side.fast.reply()
                    self.action_pub.publish(answer)
                return
            problem = side.admit(raw)
            if problem is not None:  # not the environment's, or not this run's
                self.rejections.reject(problem, f"a StepState without the environment's tag for agent "
                                                f"{self.config.agent_id!r} ({len(raw)} bytes)")
                return
            self.heard_at = time.monotonic()
            self._offer(raw)
        except Stopped:  # a stop came while the learner waited for the oracle: no answer, the loop ends
            pass

    def _offer(self, raw: bytes) -> None:
        """The general path: the state parsed, offered to the agent's side, its answer encoded."""
        try:
            obs, previous = self.wire.observation(raw, self.agent_ids, self.task.num_agents)
        except ProtocolError as err:
            self.rejections.reject("malformed", f"StepState: {err}")
            return
        try:
            answer = self.side.offer(obs, previous)
        except RejectedInput as err:
            self.rejections.reject(err.reason, str(err))
            return
        if answer is None:  # a repeat: the same reply again
            self.action_pub.publish(self.side.reply)
            return
        encoded = self.wire.answer(self.config.agent_id, obs, answer.component, answer.found, self.agent_ids, self.key)
        if answer.closes:
            self._close(obs.episode)
        self._publish(encoded, obs.episode, obs.step, answer.found)

    def _answered_fast(self) -> None:
        """The compiled step's answer when it is not the usual plain one: with discoveries (the general
        encoder writes it, at the state's time), at an episode's end (a checkpoint may be due), or timed."""
        fast = self.side.fast
        episode, step, _ = self.side.last_key
        found = fast.found()
        if found:
            self.wire.stamp_ns = fast.stamp_ns()
            obs = StateObservation(episode, step, (0, 0), 0.0, False, False, ())  # only its (episode, step) is used
            component = None if fast.ended else fast.component
            answer = self.wire.answer(self.config.agent_id, obs, component, found, self.agent_ids, self.key)
        else:
            answer = fast.reply()
        if fast.ended and self.side.closes:
            self._close(episode)
        self._publish(answer, episode, step, found)

    def _close(self, episode: int) -> None:
        """This agent's last answer of the episode is about to go: the run's end, a checkpoint when due."""
        self.done = self.side.done
        if self.checkpoints is not None and (self.checkpoint_every_end or checkpoint_due(
                episode, self.episodes, self.config.checkpoint_every)):
            self.checkpoints.save(episode + 1, self.learner, {"cost": self.oracle})

    def _publish(self, answer: bytes, episode: int, step: int, found: list[Discovery]) -> None:
        if self.timeline is None:
            self.action_pub.publish(answer)
        else:
            decided = now()
            self.action_pub.publish(answer)
            self.timeline.decided(episode, step, self._arrived, decided)
        self.side.reply = answer
        if found:
            self.discoveries_pub.publish(
                self.wire.discoveries(self.config.agent_id, episode, step, found, self.agent_ids))

    # --- helpers ---------------------------------------------------------------------


def answer(node: AgentNode, stop: StopRequest) -> int:
    node.join()
    timeout = node.config.peer_timeout
    with spinning(node) as executor:
        while not node.done and not stop.requested:  # requested: also when the context is shut down
            executor.spin_once(timeout_sec=0.1)
            silent = 0.0 if node.heard_at is None else time.monotonic() - node.heard_at
            if silent > timeout:
                message = (f"the environment has been silent for {silent:.1f} s (peer_timeout {timeout} s): "
                           f"agent {node.config.agent_id!r} stops")
                node.get_logger().error(message)
                print(f"adrl_agent: error: {message}", flush=True)
                return 1
        linger = time.monotonic() + 0.5  # answer a last resend, if any
        while rclpy.ok() and time.monotonic() < linger and not stop.requested:
            executor.spin_once(timeout_sec=0.05)
    return STOPPED_EXIT_CODE if stop.requested else 0


def main(args: list[str] | None = None) -> None:
    # the oracle client's executor thread must not outlive the process
    run_node("adrl_agent", AgentNode, answer, args, close=lambda node: node.oracle.close())


if __name__ == "__main__":
    main()
