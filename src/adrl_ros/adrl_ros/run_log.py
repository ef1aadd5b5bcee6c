"""Recording (and serving live) a run from inside the environment node.

The environment publishes almost everything a run records, so it records those
messages itself (serialised once, in C, as it publishes them; written here, or by a
writer process with ADRL_RECORDING_WRITER=process: adrl/logs/writer_process.py) and subscribes only to the
low-volume topics of the others (the agents' discoveries and diagnostics, every
node's /rosout). Compared with a separate recorder process
this costs the lockstep a few percent instead of a quarter on a 2-core machine
(benchmarks/bench_distributed.py). The messages go to the run's sinks: the MCAP
recording, a live Foxglove server, or both (adrl/logs/sinks.py).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Log
from rclpy.node import Node

from adrl.errors import AdrlError
from adrl.json_files import dumps
from adrl.logs.live import LiveServer
from adrl.logs.recorder import McapRecorder
from adrl.logs.sinks import MessageSink, add_run_topics, joined
from adrl.logs.writer_process import RecordingProcess, open_recording
from adrl.messages import Wire
from adrl.names import DIAGNOSTICS_TOPIC, DISCOVERIES_TOPIC, RECORDED_TOPICS, ROSOUT_TOPIC, RUN_CONFIG_TOPIC
from adrl_ros import qos
from adrl_ros.types import message_class


class RunLog:
    """The run's sinks, fed by the node's own publications and a few raw subscriptions."""

    def __init__(self, node: Node, wire: Wire, sinks: Sequence[MessageSink], run_config: dict[str, Any],
                 seed: int, recorder: RecordingProcess | McapRecorder | None = None, carried: bool = False) -> None:
        self.sink = joined(sinks)
        self.recorder = recorder
        add_run_topics(self.sink, wire.topic_types)
        if not carried:  # a run going on from a checkpoint has its configuration in the part it carried over
            self.record_raw(RUN_CONFIG_TOPIC, wire.run_config(dumps({"config": run_config, "seed": seed},
                                                                          sort_keys=True)))
        for topic, kind in ((DISCOVERIES_TOPIC, message_class(wire.DISCOVERIES)), (DIAGNOSTICS_TOPIC, DiagnosticArray),
                            (ROSOUT_TOPIC, Log)):
            node.create_subscription(kind, topic, self._recorder_of(topic), qos.profile_of(RECORDED_TOPICS[topic]),
                                     raw=True)

    @classmethod
    def open(cls, node: Node, wire: Wire, config: Any, carry: dict[str, int] | None = None) -> RunLog | None:
        """The environment's sinks from its EnvNodeConfig: the recording (``record``) and a live Foxglove
        server (``foxglove``); None when it has neither. ``carry``: a run going on from a checkpoint keeps
        these first messages per topic of the recording it had (the rest is cut: it will be recorded again)."""
        try:
            run_config = json.loads(config.run_config)
        except json.JSONDecodeError as err:
            raise AdrlError(f"run_config is not JSON ({err}); expected the run's configuration") from err
        sinks: list[MessageSink] = []
        recorder = None
        if config.record:
            record = Path(config.record)
            before = record.with_name(record.name + ".before-restart")
            if carry is not None and record.exists():
                os.replace(record, before)
            if carry is not None and not before.exists():
                raise AdrlError(f"{record} is gone: a run going on from a checkpoint keeps what it recorded before it")
            recorder = open_recording(record, flush_period=config.flush_period)
            recorder.add_run_metadata(run_config, config.seed)
            if carry is not None:
                recorder.copy_from(before, carry)
                before.unlink()
            sinks.append(recorder)
        if config.foxglove:
            live = LiveServer(config.foxglove, wire.topic_types)
            sinks.append(live)
            node.get_logger().info(f"serving Foxglove on {live.url}")
            print(f"adrl_env: serving Foxglove on {live.url}", flush=True)
        return cls(node, wire, sinks, run_config, config.seed, recorder, carry is not None) if sinks else None

    def record_raw(self, topic: str, raw: bytes) -> None:
        now = time.time_ns()
        self.sink.write(topic, raw, now, now)

    def _recorder_of(self, topic: str) -> Any:
        def message_callback(raw: bytes) -> None:
            self.record_raw(topic, raw)

        return message_callback

    def flush_if_due(self) -> None:
        self.sink.maybe_flush()

    def recorded(self) -> dict[str, int] | None:
        """Messages per topic recorded so far, all on disk (a checkpoint keeps them: adrl/runtime/run_checkpoints.py)."""
        if self.recorder is None:
            return None
        self.recorder.flush()
        return dict(self.recorder.counts)

    def close(self) -> None:
        self.sink.close()
