"""The agent node's joining: the registration with the environment, the learner (fresh or resumed from a
checkpoint) and its side of the step protocol, with the compiled answer as its fast path.

A mixin of ``AgentNode`` (agent_node.py); nothing here runs once the run has started.
"""

from __future__ import annotations

import os
import socket
from pathlib import Path
from typing import Any

from adrl_ros.checked_client import check_answers
from adrl_ros.executors import spinning
from adrl_ros.lifecycle import wait_until
from adrl_ros.service_calls import RenewingClient
from adrl_ros.startup import Stopped, settle_heap
from adrl_ros.types import message_class

from adrl.auth import ENV, registered_tag_problem, registration_tag, session_key
from adrl.checkpoint_files import CheckpointRefused
from adrl.continuous.learner import PlaneSarsa
from adrl.continuous.plane_task import PlaneTask
from adrl.continuous.team_learner import PlaneJal
from adrl.errors import AdrlError
from adrl.kernels.warm import compile_agent
from adrl.learners.registry import build_learner
from adrl.learners.variants import variant_config
from adrl.messages import PlaneWire, to_state
from adrl.names import ACTION_TOPIC, DISCOVERIES_TOPIC, HOST_VARIABLE, REGISTER_SERVICE, STATE_TOPIC
from adrl.protocol.agent_side import AgentSide
from adrl.protocol.events import events_from_environment
from adrl.rng import stream_for
from adrl.runtime.run_checkpoints import NodeCheckpoints, agent_node
from adrl.worlds.greedy import greedy_due
from adrl.worlds.tasks import Task
from adrl_interfaces.srv import Register
from adrl_ros import qos


class RegistrationRefused(AdrlError):
    """The environment refused this agent's id."""


class Joining:
    """The joining half of ``AgentNode`` (its attributes are the node's)."""

    def join(self: Any) -> None:
        """Wait for the oracle, register with the environment, build the learner, start listening."""
        self.oracle.wait(self.config.register_timeout)
        reply = self._register()
        self.agent_ids = tuple(reply.agent_ids)
        self.index = reply.index
        self.episodes = reply.episodes
        self.greedy_every = reply.greedy_every
        task = self._task(reply)
        self.task = task
        rng = stream_for(self.config.seed, self.config.run, self.index, task.num_agents)
        self.checkpoints = NodeCheckpoints(  # the config has a key file when it has checkpoint_dir
            Path(self.config.checkpoint_dir), agent_node(self.config.agent_id), self.config.checkpoint_hash,
            self.keys.own, self.config.allow_other_version) if self.config.checkpoint_dir and self.keys else None
        resumed = self._resumed()
        self.learner = resumed if resumed is not None else self._learner(task, rng)
        self.side = AgentSide(self.learner, self.index, task, self.episodes, lambda episode: greedy_due(
            episode, self.episodes, self.greedy_every), self.config.resume_from,
            events_from_environment(f"agent-{self.config.agent_id}"))
        self.side.session_key = self.key
        if self.config.engine == "compiled":
            from adrl.kernels.agent import CompiledLearner
            from adrl.kernels.wire import CompiledAnswer

            if isinstance(self.learner, CompiledLearner):  # the usual step in one compiled call
                self.side.fast = CompiledAnswer(self.learner, self.config.agent_id, self.key, self.side.expect,
                                                self.side.sent)

        wire = self.wire
        self.action_pub = self.create_publisher(message_class(wire.ANSWER), ACTION_TOPIC, qos.STEP)
        self.discoveries_pub = self.create_publisher(message_class(wire.DISCOVERIES), DISCOVERIES_TOPIC, qos.STEP)
        self.create_subscription(message_class(wire.STATE), STATE_TOPIC, self.state_callback, qos.STEP, raw=True)
        self.get_logger().info(f"agent {self.config.agent_id!r} is agent {self.index} of {list(self.agent_ids)}, "
                               f"learner {self.config.learner}")
        settle_heap()  # the learner and its kernels are built: out of the collector's sight

    def _task(self: Any, reply: Register.Response) -> Task | PlaneTask:
        """The task the registration's answer describes: a continuous task's frame (then the plane's codec and
        cost questions from here on), or a tile task's goal and extent (its compiled learner loaded now)."""
        if len(reply.frame):
            self.wire = PlaneWire()
            self.oracle.on_plane()
            return PlaneTask.of_frame(reply.task, len(self.agent_ids), list(reply.frame))
        extent = (int(reply.extent[0]), int(reply.extent[1])) if len(reply.extent) == 2 else None
        task = Task(reply.task, to_state(list(reply.goal)), len(self.agent_ids), extent)  # type: ignore[arg-type]
        if self.config.engine == "compiled" and task.rules.compiled is not None:
            compile_agent(task.kind)  # loads the compiled learner (compiles it on a cold cache) before the first state
        return task

    def _learner(self: Any, task: Task | PlaneTask, rng: Any) -> Any:
        """A fresh learner: on a continuous task the readable PlaneSarsa or PlaneJal."""
        if isinstance(task, PlaneTask):  # the robot's or the team's readable learner, of the configured variant
            kind = PlaneJal if task.team else PlaneSarsa
            return kind(task, self.index, variant_config(self.config.learner, self.learner_config), self.oracle, rng)
        return build_learner(self.config.learner, task, self.index, self.learner_config, self.oracle, rng,
                             self.config.engine)

    def _resumed(self: Any) -> Any:
        """The learner as the checkpoint after ``resume_from`` episodes left it (None: a fresh start)."""
        if not self.config.resume_from:
            return None
        if self.checkpoints is None:
            raise AdrlError(f"resume_from={self.config.resume_from} needs checkpoint_dir (the run folder)")
        try:
            return self.checkpoints.load(self.config.resume_from, {"cost": self.oracle})
        except CheckpointRefused as err:
            raise AdrlError(str(err)) from None

    def _register(self: Any) -> Register.Response:
        """Join the run. With keys, in two rounds (adrl/auth/tags.py): ask for the run's nonce, then register
        with a tag over it; an answer without the environment's tag over this process's session is counted
        and waited past (a forger's), so only this run's environment decides. A stretch of repeats without
        an answer asks again on a fresh client (adrl_ros/service_calls.py). Sets the session key."""
        timeout = self.config.register_timeout
        pair = self.keys.with_peer(ENV) if self.keys is not None else None
        refused: list[str] = []

        def check(response: Register.Response) -> str | None:
            return registered_tag_problem(pair, bytes(response.nonce), self.session, response)

        def note(problem: str, response: Register.Response) -> None:
            refused.append(response.message)
            self.rejections.reject(f"registration_{problem}", f"a registration answer without the "
                                   f"environment's tag: {response.message!r}")

        def make() -> Any:
            client = self.create_client(Register, REGISTER_SERVICE)
            return check_answers(client, check, note) if pair is not None else client

        clients = RenewingClient(make, self.destroy_client)
        if not wait_until(lambda t: clients.client.wait_for_service(timeout_sec=t), timeout, self.stop):
            self._raise_if_stopped()
            raise RegistrationRefused(f"no environment answered on {REGISTER_SERVICE} within {timeout} s")
        request = Register.Request(agent_id=self.config.agent_id, learner=self.config.learner, session=self.session,
                                   host=os.environ.get(HOST_VARIABLE) or socket.gethostname())
        try:
            with spinning(self) as executor:
                if pair is not None:
                    first = self._call(clients, executor, request, timeout, refused)
                    request.nonce = first.nonce
                    request.tag = list(registration_tag(pair, bytes(first.nonce), request.agent_id,
                                                        request.learner, request.session, request.host))
                response = self._call(clients, executor, request, timeout, refused)
        finally:
            clients.close()
        if clients.renewals:
            self.get_logger().warning(f"registration answered on a fresh client ({clients.renewals} renewal(s)): "
                                      f"the earlier one stopped completing calls")
        if not response.accepted:
            raise RegistrationRefused(f"registration refused: {response.message}")
        if pair is not None:
            self.key = session_key(pair, bytes(response.nonce), self.session)
        return response

    def _call(self: Any, clients: RenewingClient, executor: Any, request: Register.Request, timeout: float,
              refused: list[str]) -> Register.Response:
        response = clients.call(request, timeout, self.stop, lambda future, t: executor.spin_until_future_complete(
            future, timeout_sec=t) or future.done())
        self._raise_if_stopped()
        if response is None:
            untagged = f" (only answers without the environment's tag came: {refused[-1]})" if refused else ""
            raise RegistrationRefused(f"registration of {self.config.agent_id!r} got no answer within {timeout} s"
                                      f"{untagged}")
        return response

    def _raise_if_stopped(self: Any) -> None:
        if self.stop is not None and self.stop.requested:
            raise Stopped(self.stop.reason or "stopped")
