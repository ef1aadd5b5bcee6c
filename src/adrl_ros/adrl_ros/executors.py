"""The executor every adrl node spins: the EventsExecutor unless ADRL_EXECUTOR=single.

Measured here (benchmarks/bench_distributed.py): a Jazzy service round trip costs
~4-5 ms with SingleThreadedExecutor.spin_until_future_complete but ~0.5 ms with
the EventsExecutor (rclpy.experimental, backported to Jazzy in rclpy 7.1.4), and
the per-callback overhead of the wait-set executors dominates the lockstep step.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from .lifecycle import StopRequest

EXECUTOR_VARIABLE = "ADRL_EXECUTOR"


def make_executor() -> Any:
    """A fresh executor of the configured kind ('events', the default, or 'single')."""
    kind = os.environ.get(EXECUTOR_VARIABLE, "events")
    if kind == "single":
        return SingleThreadedExecutor()
    if kind != "events":
        raise ValueError(f"{EXECUTOR_VARIABLE}={kind!r} is not accepted; use 'events' or 'single'")
    from rclpy.experimental.events_executor import EventsExecutor

    return EventsExecutor()


@contextmanager
def spinning(node: Node, executor: Any | None = None) -> Iterator[Any]:
    """``executor`` (default: a fresh one of the configured kind) with ``node`` added; on leaving, the
    node is removed and the executor shut down.

    Always leave through here before ``destroy_node``: a node still added to an
    (uncollected) EventsExecutor is "in use", and ``destroy_node`` then waits for it
    at 100 % CPU forever (seen once at an environment's exit after a completed run).
    """
    executor = make_executor() if executor is None else executor
    executor.add_node(node)
    try:
        yield executor
    finally:
        executor.remove_node(node)
        executor.shutdown()


def spin_until_shutdown(node: Node, stop: StopRequest | None = None, until: Callable[[], bool] | None = None) -> None:
    """Spin ``node`` on a fresh executor until the context shuts down, ``stop`` is requested or ``until()``.

    Polls every 0.1 s: a blocking spin() was once seen to miss the wake-up of a
    first SIGTERM and never return.
    """
    with spinning(node) as executor:
        while rclpy.ok() and not (stop is not None and stop.requested) and not (until is not None and until()):
            executor.spin_once(timeout_sec=0.1)
