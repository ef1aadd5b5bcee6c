"""A service call that asks again when its answer is overdue.

A Jazzy service drops its response when the client's response reader is not
matched yet (a client that just started, a busy machine): the request arrives
and is served, the answer is lost, and a plain ``call_async`` waits forever.
Callers here make requests that are safe to repeat (cost queries are pure, a
registration carries its session token), so a repeat after a growing pause is
the cure (docs/design.md, "Services on Jazzy").
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from rclpy.task import Future

from adrl_ros.lifecycle import StopRequest, wait_until

RETRY_AFTER = 0.5
"""Seconds to wait for an answer before asking again (doubling each time, up to the timeout)."""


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
