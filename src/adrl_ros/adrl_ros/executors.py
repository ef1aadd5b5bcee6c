"""The executor every adrl node spins: the EventsExecutor unless ADRL_EXECUTOR=single.

Measured here (benchmarks/bench_distributed.py): a Jazzy service round trip costs
~4-5 ms with SingleThreadedExecutor.spin_until_future_complete but ~0.5 ms with
the EventsExecutor (rclpy.experimental, backported to Jazzy in rclpy 7.1.4), and
the per-callback overhead of the wait-set executors dominates the lockstep step.
"""

from __future__ import annotations

import os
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


def spin_until_shutdown(node: Node, stop: StopRequest | None = None) -> None:
    """Spin ``node`` on a fresh executor until the context shuts down or ``stop`` is requested.

    Polls every 0.1 s: a blocking spin() was once seen to miss the wake-up of a
    first SIGTERM and never return.
    """
    executor = make_executor()
    executor.add_node(node)
    while rclpy.ok() and not (stop is not None and stop.requested):
        executor.spin_once(timeout_sec=0.1)
