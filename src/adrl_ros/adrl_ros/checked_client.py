"""A service client that takes only answers passing a check, and waits on for the real one.

Anyone on the domain can serve a service's name too, and rclpy completes a call with the first
answer that arrives for it: a forger that answers first would decide it. Here each answer that
comes for a pending call is checked first (adrl/auth/tags.py); one that fails is counted, named,
and dropped, and the call stays pending until an answer that passes (the real server's) arrives.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.client import Client
from rclpy.task import Future


class _Checked:
    """What the executor completes for a pending call: the call's future, behind the check."""

    def __init__(self, future: Future, check: Callable[[Any], str | None], refused: Callable[[str, Any], None]
                 ) -> None:
        self._future, self._check, self._refused = future, check, refused

    def _set_executor(self, executor: Any) -> None:
        self._future._set_executor(executor)

    def set_result(self, response: Any) -> None:
        problem = self._check(response)
        if problem is None:
            self._future.set_result(response)
        else:
            self._refused(problem, response)


def check_answers(client: Client, check: Callable[[Any], str | None], refused: Callable[[str, Any], None]) -> Client:
    """``client`` (rclpy's, as ``create_client`` made it) with every answer checked: ``check(response)`` says
    what is wrong (None: take it), ``refused(problem, response)`` counts what is not taken."""
    pending = client.get_pending_request

    def get_pending_request(sequence_number: int) -> Any:  # what rclpy's executor completes (executors.py)
        return _Checked(pending(sequence_number), check, refused)

    client.get_pending_request = get_pending_request  # type: ignore[method-assign]
    return client
