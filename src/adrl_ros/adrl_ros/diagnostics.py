"""Counting and reporting rejected input on /diagnostics."""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from adrl.names import DIAGNOSTICS_TOPIC


class RejectionCounter:
    """Logs every rejected message and publishes the counts per reason.

    ``stamp_ns`` gives the header's time: the run's step time where the node has one
    (adrl/views.py, one clock for every header), else the node's clock."""

    def __init__(self, node: Node, stamp_ns: Callable[[], int] | None = None) -> None:
        self._node = node
        self._stamp_ns = stamp_ns or (lambda: node.get_clock().now().nanoseconds)
        self._publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self.counts: Counter[str] = Counter()
        self.notes: dict[str, str] = {}
        """Other facts for /diagnostics besides the counts (e.g. how long an agent was silent)."""
        self._published_at = 0.0

    def reject(self, reason: str, detail: str) -> None:
        self.counts[reason] += 1
        self._node.get_logger().warning(f"rejected ({reason}): {detail}")
        self.publish()

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def publish_if_changed(self, period: float = 1.0) -> None:
        """A heartbeat: publish the counts at most once per period."""
        if time.monotonic() - self._published_at >= period:
            self.publish()

    def publish(self) -> None:
        self._published_at = time.monotonic()
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if self.counts else DiagnosticStatus.OK,
            name=f"{self._node.get_name()}: rejected messages",
            message=f"{self.total} rejected",
            hardware_id="adrl",
            values=[KeyValue(key=k, value=str(v)) for k, v in sorted(self.counts.items())]
            + [KeyValue(key=k, value=v) for k, v in sorted(self.notes.items())],
        )
        msg = DiagnosticArray(status=[status])
        sec, nanosec = divmod(self._stamp_ns(), 1_000_000_000)
        msg.header.stamp = Time(sec=sec, nanosec=nanosec)
        self._publisher.publish(msg)
