"""Where a run's messages go: the MCAP recording, a live Foxglove server, or both (a Tee).

Every sink takes the same calls as the recorder: ``add_topic`` once per topic,
``write`` per message (CDR bytes, times in ns since the epoch), ``maybe_flush``
now and then, ``close`` at the end.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Protocol

from ..names import LATCHED_TOPIC, RECORDED_TOPICS, RUN_CONFIG_TOPIC, RUN_CONFIG_TYPE
from .rosbag2 import qos_yaml


class MessageSink(Protocol):
    def add_topic(self, topic: str, type_name: str, qos: str | None = None) -> None: ...

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None: ...

    def maybe_flush(self) -> None: ...

    def close(self) -> object: ...


def joined(sinks: Sequence[MessageSink]) -> MessageSink:
    """One sink for several: the sink itself when there is one (a write is on the run's critical path)."""
    return sinks[0] if len(sinks) == 1 else Tee(sinks)


def add_run_topics(sink: MessageSink, types: Mapping[str, str] | None = None) -> None:
    """Every topic an adrl run records, with the QoS its publishers offer (adrl.names); ``types``: the per-step
    topics' types where they are not the tile tasks' (a continuous task's: ``PlaneWire.topic_types``)."""
    for topic, spec in RECORDED_TOPICS.items():
        sink.add_topic(topic, (types or {}).get(topic, spec.type),
                       qos_yaml(durability=spec.durability, depth=spec.depth, history=spec.history))
    sink.add_topic(RUN_CONFIG_TOPIC, RUN_CONFIG_TYPE, qos_yaml(**LATCHED_TOPIC))


class Tee:
    """One sink that writes to several; closing closes each, even when one fails."""

    def __init__(self, sinks: Sequence[MessageSink]) -> None:
        self.sinks = list(sinks)

    def add_topic(self, topic: str, type_name: str, qos: str | None = None) -> None:
        for sink in self.sinks:
            sink.add_topic(topic, type_name, qos)

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        for sink in self.sinks:
            sink.write(topic, data, log_time, publish_time)

    def maybe_flush(self) -> None:
        for sink in self.sinks:
            sink.maybe_flush()

    def close(self) -> None:
        errors: list[BaseException] = []
        for sink in self.sinks:
            try:
                sink.close()
            except Exception as err:  # close the others first
                errors.append(err)
        if errors:
            raise errors[0]
