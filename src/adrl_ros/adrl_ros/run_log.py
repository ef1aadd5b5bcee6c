"""Recording a run from inside the environment node.

The environment publishes almost everything a run records, so it writes those
messages itself (serialised once, in C, as it publishes them) and subscribes
only to the agents' low-volume topics (discoveries, diagnostics). Compared with
a separate recorder process this costs the lockstep a few percent instead of a
quarter on a 2-core machine (benchmarks/bench_distributed.py).
"""

from __future__ import annotations

import json
import time
from typing import Any

from adrl_interfaces.msg import Discoveries
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node

from adrl.logs.recorder import McapRecorder
from adrl.messages import Wire
from adrl.names import DIAGNOSTICS_TOPIC, DISCOVERIES_TOPIC, RUN_CONFIG_TOPIC
from adrl_ros import qos


class RunLog:
    """An MCAP file fed by the node's own publications and a few raw subscriptions."""

    def __init__(self, node: Node, wire: Wire, path: str, run_config: dict[str, Any], seed: int,
                 flush_period: float) -> None:
        self.recorder = McapRecorder(path, flush_period=flush_period)
        self.recorder.add_run_metadata(run_config, seed)
        self.recorder.add_run_topics()
        self.record_raw(RUN_CONFIG_TOPIC, wire.run_config(json.dumps({"config": run_config, "seed": seed},
                                                                      sort_keys=True)))
        for topic, kind in ((DISCOVERIES_TOPIC, Discoveries), (DIAGNOSTICS_TOPIC, DiagnosticArray)):
            node.create_subscription(kind, topic, self._recorder_of(topic), qos.STEP, raw=True)

    def record_raw(self, topic: str, raw: bytes) -> None:
        now = time.time_ns()
        self.recorder.write(topic, raw, now, now)

    def _recorder_of(self, topic: str) -> Any:
        def message_callback(raw: bytes) -> None:
            self.record_raw(topic, raw)

        return message_callback

    def flush_if_due(self) -> None:
        self.recorder.maybe_flush()

    def close(self) -> dict[str, int]:
        return self.recorder.close()
