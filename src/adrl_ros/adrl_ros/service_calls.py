"""A service call that asks again when its answer is overdue.

A Jazzy service drops its response when the client's response reader is not
matched yet (a client that just started, a busy machine): the request arrives
and is served, the answer is lost, and a plain ``call_async`` waits forever.
Callers here make requests that are safe to repeat (cost queries are pure, a
registration carries its session token), so a repeat after a growing pause is
the cure (docs/design.md, "Services on Jazzy").

A client can also stop completing calls altogether: a registration the
environment logged as served went unanswered for a minute through seven
repeats (a CI run of tests/ros/test_differential.py, 2026-12-21). A one-time
exchange therefore asks on a fresh client when a stretch of repeats brings
nothing (``RenewingClient``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from rclpy.task import Future

from adrl_ros.lifecycle import StopRequest, wait_until

RETRY_AFTER = 0.5
"""Seconds to wait for an answer before asking again (doubling each time, up to the timeout)."""

RENEW_AFTER = 7.5
"""Seconds of unanswered asking (four tries: 0.5 + 1 + 2 + 4 s of waiting) after which ``RenewingClient``
asks on a fresh client."""


def call_patiently(client: Any, request: Any, timeout: float, stop: StopRequest | None,
                   wait_done: Callable[[Future, float], bool]) -> tuple[Any | None, int]:
    """(response or None when time ran out or a stop came, retries made).

    ``wait_done(future, slice)`` blocks up to ``slice`` seconds and says whether the future is done:
    spin an executor there, or wait on an event when another thread spins.
    """
    deadline = time.monotonic() + timeout
    patience = RETRY_AFTER
    retries = 0
    while True:
        future = client.call_async(request)
        left = deadline - time.monotonic()
        if wait_until(lambda t, future=future: wait_done(future, t), min(patience, max(left, 0.0)), stop) and \
                future.result() is not None:
            return future.result(), retries
        client.remove_pending_request(future)
        if (stop is not None and stop.requested) or time.monotonic() >= deadline:
            return None, retries
        retries += 1
        patience *= 2


class RenewingClient:
    """A service client that can be swapped for a fresh one: new DDS endpoints, nothing queued, nothing owed.

    ``make()`` builds a client (rclpy's, checked or not); the node's executor picks up a client made while it
    spins (``Node.create_client`` wakes it).
    """

    def __init__(self, make: Callable[[], Any], destroy: Callable[[Any], Any]) -> None:
        self._make, self._destroy = make, destroy
        self.client = make()
        self.renewals = 0
        """How many times a stalled client was replaced."""

    def call(self, request: Any, timeout: float, stop: StopRequest | None,
             wait_done: Callable[[Future, float], bool], renew_after: float = RENEW_AFTER) -> Any | None:
        """The response (None when time ran out or a stop came): ``call_patiently`` for up to ``renew_after``
        seconds at a time, each stretch after the first on a fresh client."""
        deadline = time.monotonic() + timeout
        while True:
            left = max(deadline - time.monotonic(), 0.0)
            response, _ = call_patiently(self.client, request, min(renew_after, left), stop, wait_done)
            if response is not None or (stop is not None and stop.requested) or time.monotonic() >= deadline:
                return response
            self._destroy(self.client)
            self.client = self._make()
            self.renewals += 1

    def close(self) -> None:
        self._destroy(self.client)
