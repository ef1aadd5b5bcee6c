"""Which agents have gone silent, for how long (docs/agent-contract.md, "Silence, partitions and hosts").

ROS-free bookkeeping for the environment's side (adrl.protocol.env_policy): an agent is silent while the current
state waits for its answer, counted from when that state was first sent or the agent
last spoke, whichever is later (a resend does not reset it). A silence of at least
``notice_after`` seconds is reported when it ends; one beyond ``timeout`` stops the run.
"""

from __future__ import annotations

from collections.abc import Iterable


class SilenceWatch:
    def __init__(self, notice_after: float, timeout: float) -> None:
        self.notice_after, self.timeout = notice_after, timeout
        self._heard: dict[str, float] = {}
        self._asked_at = 0.0
        self._silent: dict[str, float] = {}
        """Agents silent beyond notice_after, and since when."""
        self.ended: dict[str, tuple[int, float]] = {}
        """Per agent: how many noticed silences ended, and the longest."""

    def asked(self, now: float) -> None:
        """A new state went out: every agent owes an answer from now."""
        self._asked_at = now

    def heard(self, agent_id: str, now: float) -> float | None:
        """The agent spoke; the length of the silence it ends, if it was long enough to notice."""
        self._heard[agent_id] = now
        since = self._silent.pop(agent_id, None)
        if since is None:
            return None
        count, longest = self.ended.get(agent_id, (0, 0.0))
        self.ended[agent_id] = count + 1, max(longest, now - since)
        return now - since

    def beyond_timeout(self, waiting_for: Iterable[str], now: float) -> tuple[str, float] | None:
        """Note the silences of the agents the state waits for; the first one silent beyond the timeout."""
        for agent_id in waiting_for:
            since = max(self._asked_at, self._heard.get(agent_id, 0.0))
            if now - since >= self.notice_after:
                self._silent.setdefault(agent_id, since)
            if now - since > self.timeout:
                return agent_id, now - since
        return None
