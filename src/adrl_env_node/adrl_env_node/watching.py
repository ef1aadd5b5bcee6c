"""The environment node's watch: the run's start, who may answer, the agents' silences, how the run stops.

A mixin of ``EnvNode`` (env_node.py); the policy is the protocol's (adrl/protocol/env_policy.py), these
methods log, note and act on what it says.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from adrl.auth import answer_tag_problem
from adrl.json_files import write_json
from adrl.names import ACTION_TOPIC, SILENT_FILE, STATE_TOPIC
from adrl_env_node.outputs import open_tracker


class Watching:
    """The watching half of ``EnvNode`` (its attributes are the node's)."""

    def _start_when_ready(self: Any) -> None:
        """The first state (or the one a checkpoint left to send) once the team is in and listening; the run
        fails when the team does not assemble within start_timeout."""
        if self.team.complete() and self._agents_subscribed():
            self.started = True
            self.tracker = open_tracker(self)
            self._send_state(self.protocol.observation or self.protocol.start(), None)
        elif time.monotonic() - self._created > self.config.start_timeout:
            missing = [a for a in self.config.agent_ids if a not in self.team.registered]
            listening = sorted(info.node_name for info in self.get_subscriptions_info_by_topic(STATE_TOPIC))
            self.get_logger().error(
                f"the run did not start within {self.config.start_timeout} s: unregistered agents {missing}, "
                f"{self.state_pub.get_subscription_count()} of {len(self.config.agent_ids)} agents + "
                f"{self.config.extra_subscribers} extra subscribers listening on {STATE_TOPIC} (nodes {listening}; "
                f"a registered agent not among them is still joining: its log says why)")
            self.failure = "the team did not assemble in time"
            self.done = True

    def _agents_subscribed(self: Any) -> bool:
        n = len(self.config.agent_ids)
        listeners = n + self.config.extra_subscribers
        return self.state_pub.get_subscription_count() >= listeners and self.count_publishers(ACTION_TOPIC) >= n

    def _heard_from(self: Any, agent_id: str) -> None:
        """An agent spoke: if it had been silent long enough to notice, say for how long (log, launcher, /diagnostics)."""
        if agent_id not in self.team.registered:
            return
        heard = self.policy.heard(agent_id, self.team.hosts[agent_id], time.monotonic())
        if heard is not None:
            notice, self.rejections.notes[f"silence of agent {agent_id}"] = heard
            self.get_logger().warning(notice)
            print(f"adrl_env: {notice}", flush=True)
            self.rejections.publish()

    def _check_silence(self: Any) -> None:
        """Stop the run when an agent the current state waits for is silent beyond peer_timeout."""
        stop = self.policy.silence_stop(self.team.hosts, time.monotonic())
        if stop is not None:
            self.silent_exit = stop.restartable
            if stop.restartable and self.config.output_dir:
                write_json(Path(self.config.output_dir) / SILENT_FILE,
                           {"agent": stop.agent_id, "host": stop.host, "silent": round(stop.silent, 1)}, indent=None)
            self._fail(stop.failure)

    def _fail(self: Any, failure: str) -> None:
        """The run cannot go on (a disagreement, a silence): say why in one line, and stop."""
        self.failure = failure
        self.get_logger().error(self.failure)
        print(f"adrl_env: error: {self.failure}", flush=True)
        self.done = True

    def _forged(self: Any, agent_id: str, episode: int, step: int, raw: bytes) -> bool:
        """An answer under a configured agent's id without the tag of its session key (counted and dropped);
        an unknown id is the protocol's to refuse."""
        if self.keys is None or agent_id not in self.config.agent_ids:
            return False
        key = self.team.session_keys.get(agent_id)
        problem = answer_tag_problem(key, raw) if key is not None else "unregistered"
        if problem is not None:
            self.rejections.reject(problem, f"an answer under agent id {agent_id!r} for episode {episode} step "
                                            f"{step} without the tag of its session key")
        return problem is not None
