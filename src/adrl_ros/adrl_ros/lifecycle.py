"""How an adrl node learns that it should stop: a signal, or its launcher gone.

rclpy's own SIGINT/SIGTERM handlers shut the ROS context down from inside the
signal handler, so a node that still has work to do on its way out (the
environment closing its recording, waiting for readers' acknowledgements) finds
its publishers invalid. adrl nodes therefore start rclpy without signal handlers
and install these: a signal only sets a reason, the node's loop sees it within
one spin period and leaves, and clean-up runs with the context still alive
(docs/agent-contract.md, "Stopping").

A node started by ``adrl launch`` also stops when its launcher dies, even by
SIGKILL: the launcher passes its PID in ``ADRL_LAUNCHER_PID``, and a changed
parent PID (the node was re-parented) counts as a stop request, as a process
supervisor would arrange. A ROS context shut down from elsewhere counts as one too.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Callable
from types import FrameType

import rclpy
from rclpy.signals import SignalHandlerOptions

from adrl.names import LAUNCHER_PID_VARIABLE, STOPPED_EXIT_CODE

__all__ = ["CONTEXT_SHUT_DOWN", "STOPPED_EXIT_CODE", "StopRequest", "init_node_process", "wait_until"]

CONTEXT_SHUT_DOWN = "the ROS context was shut down"

PARENT_CHECK = 0.05
"""Seconds between looks at the parent PID and the ROS context (a system call, a lock: ~1 us each, asked
after every callback of a run): a launcher's death is noticed within a spin period anyway."""


class StopRequest:
    """Set by SIGINT, SIGTERM, the launcher's death or the ROS context's shutdown; ``reason`` says which."""

    def __init__(self) -> None:
        self.reason: str | None = None
        parent = os.environ.get(LAUNCHER_PID_VARIABLE, "")
        self._launcher = int(parent) if parent.isdigit() else None
        self._parent_checked = 0.0
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self._on_signal)

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        self.reason = f"stopped by {signal.Signals(signum).name}"

    def ignore_further(self) -> None:
        """From here on the node only tears down: a repeated signal must not kill it half-way
        (rclpy's shutdown may restore the default handlers)."""
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, signal.SIG_IGN)

    @property
    def requested(self) -> bool:
        """Asked after every callback: the parent and the context are looked up at most every PARENT_CHECK s."""
        if self.reason is None:
            now = time.monotonic()
            if now - self._parent_checked >= PARENT_CHECK:
                self._parent_checked = now
                if self._launcher is not None and os.getppid() != self._launcher:
                    self.reason = f"stopped because its launcher (PID {self._launcher}) is gone"
                elif not rclpy.ok():
                    self.reason = CONTEXT_SHUT_DOWN
        return self.reason is not None


def init_node_process(args: list[str] | None = None) -> StopRequest:
    """rclpy.init without rclpy's signal handlers, and the node's stop request."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    return StopRequest()



def wait_until(ready: Callable[[float], bool], timeout: float, stop: StopRequest | None) -> bool:
    """Call ``ready(slice)`` (which may block for ``slice`` seconds) until it is true, time runs out,
    or a stop is requested; True when ready."""
    deadline = time.monotonic() + timeout
    while not (stop is not None and stop.requested):
        left = deadline - time.monotonic()
        if left <= 0:
            return False
        if ready(min(0.2, left)):
            return True
    return False
