"""The environment's side of the step protocol over time: resends, disagreements and silences.

``EnvProtocol`` (env_side.py) says what an answer does; this says what the environment does while
answers do not come (docs/agent-contract.md, "What the environment does with a late, missing or
invalid answer", "Silence, partitions and hosts"): the current state goes out again every
``resend_period``; an invalid action after ``DISAGREE_AFTER`` resends of its step is a disagreement
about the action sets, and the run stops; an agent the state waits for that stays silent beyond the
timeout stops the run. ROS-free: the environment node passes the clock's readings in and acts on
what comes back, so tests drive it with made-up times.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

from ..worlds.environment import StateObservation
from .env_side import EnvProtocol, RejectedInput
from .silence import SilenceWatch

SILENCE_NOTICE = 1.0
"""Seconds without an answer from an agent after which its silence is reported once it speaks again
(a healthy agent answers within milliseconds; resends come every resend_period)."""

DISAGREE_AFTER = 2
"""Resends of one step after which an invalid answer is taken for a disagreement: a learner that
follows the protocol answers every resend the same (docs/agent-contract.md), a forger rarely keeps up."""


class SilenceStop(NamedTuple):
    """An agent silent beyond the timeout: why the run stops, and whether its launcher may restart it."""

    agent_id: str
    host: str
    silent: float
    failure: str
    restartable: bool
    """With step_timeout: the run ends for the launcher to restart it (else peer_timeout ended it)."""


class EnvPolicy:
    """When to resend, when an invalid answer is a disagreement, when a silence stops the run."""

    def __init__(self, protocol: EnvProtocol, resend_period: float, peer_timeout: float,
                 step_timeout: float) -> None:
        self.protocol, self.resend_period = protocol, resend_period
        self.peer_timeout, self.step_timeout = peer_timeout, step_timeout
        self.silences = SilenceWatch(SILENCE_NOTICE, step_timeout or peer_timeout)
        self._sent_at: float | None = None
        """When a state last went out (None: none yet)."""
        self._resent_step: tuple[int, int] | None = None
        """(episode, step) of the last resend (None: none yet)."""
        self._resends = 0
        """How often that step was resent."""

    def sent(self, now: float) -> None:
        """A state went out, new or resent: the next resend is due ``resend_period`` from now."""
        self._sent_at = now

    def asked(self, now: float) -> None:
        """A new step's state went out: every agent owes an answer from now (a resend does not reset it)."""
        self.silences.asked(now)

    def resend_due(self, now: float) -> bool:
        """Whether the answers to the last state are overdue; True counts a resend of its step (the caller
        sends it again and calls ``sent``)."""
        if self._sent_at is None or now - self._sent_at <= self.resend_period:
            return False
        obs = self.protocol.observation
        if obs is not None:
            key = (obs.episode, obs.step)
            self._resends = self._resends + 1 if key == self._resent_step else 1
            self._resent_step = key
        return True

    def resends_of(self, obs: StateObservation) -> int:
        return self._resends if self._resent_step == (obs.episode, obs.step) else 0

    def disagreement(self, err: RejectedInput, before: StateObservation | None) -> str | None:
        """Why the run stops, when a refused answer to the state ``before`` is a disagreement about the
        agent's set (resending cannot change that); None: it was counted, the run waits on."""
        if err.reason != "invalid_action" or before is None or self.resends_of(before) < DISAGREE_AFTER:
            return None
        return f"an agent and the environment disagree about its action set: {err}"

    def heard(self, agent_id: str, host: str, now: float) -> tuple[str, str] | None:
        """An agent spoke: if it had been silent long enough to notice, the notice and its /diagnostics
        note (``silence of agent x``: the longest silence of how many, and where)."""
        silent = self.silences.heard(agent_id, now)
        if silent is None:
            return None
        count, longest = self.silences.ended[agent_id]
        return (f"agent {agent_id!r} on {host} was silent for {silent:.1f} s; the run goes on",
                f"longest {longest:.1f} s of {count} (on {host})")

    def silence_stop(self, hosts: Mapping[str, str], now: float) -> SilenceStop | None:
        """The stop, when an agent the current state waits for is silent beyond the timeout."""
        beyond = self.silences.beyond_timeout(self.protocol.missing(), now)
        if beyond is None:
            return None
        agent_id, silent = beyond
        host = hosts.get(agent_id, "an unknown host")
        if self.step_timeout:
            return SilenceStop(agent_id, host, silent, f"agent {agent_id!r} on {host} has been silent for {silent:.1f} "
                               f"s (step_timeout {self.step_timeout} s): the run stops (its launcher may restart "
                               f"it)", True)
        return SilenceStop(agent_id, host, silent, f"agent {agent_id!r} on {host} has been silent for {silent:.1f} s "
                           f"(peer_timeout {self.peer_timeout} s): the run stops", False)
