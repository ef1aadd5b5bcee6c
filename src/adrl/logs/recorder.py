"""Write runs to MCAP in rosbag2's layout, from CDR bytes; no ROS needed.

rosbag2 layout: profile ``ros2``; one schema per type with encoding
``ros2msg`` and the full definition (dependencies concatenated); channels
with message encoding ``cdr`` and ``offered_qos_profiles`` metadata; a
``rosbag2`` metadata record (``serialized_metadata``) written at close; log and
publish times in nanoseconds.

Crash safety: the writer closes its chunk and flushes the file at least every
``flush_period`` seconds (and whenever a chunk fills), so after SIGKILL the file
holds every chunk completed up to then: at most about one flush period is lost,
and ``repair`` rebuilds the summary of what survived.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from pathlib import Path
from typing import IO, Any

import yaml
from mcap.writer import CompressionType, Writer

from ..names import RECORDED_COUNTS_SUFFIX
from .errors import LogError
from .msgdefs import full_definition

ADRL_METADATA = "adrl_run"
"""Name of the metadata record that holds the run's configuration and seed."""
ROSBAG2_METADATA = "rosbag2"
DURATION_MAX = {"sec": 2147483647, "nsec": 4294967295}


def qos_yaml(reliability: str = "reliable", durability: str = "volatile", depth: int = 1000,
             history: str = "keep_all") -> str:
    """offered_qos_profiles in the form rosbag2 (Jazzy) writes."""
    profile = {
        "history": history, "depth": depth, "reliability": reliability, "durability": durability,
        "deadline": DURATION_MAX, "lifespan": DURATION_MAX, "liveliness": "automatic",
        "liveliness_lease_duration": DURATION_MAX, "avoid_ros_namespace_conventions": False,
    }
    return yaml.safe_dump([profile], sort_keys=False)


class McapRecorder:
    """An MCAP file being written; one channel per topic."""

    def __init__(self, path: str | Path, flush_period: float = 0.5, chunk_size: int = 256 * 1024) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.flush_period = flush_period
        self._file: IO[bytes] = open(self.path, "wb")
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="adrl")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._types: dict[str, str] = {}
        self._qos: dict[str, str] = {}
        self.counts: Counter[str] = Counter()
        self._first = self._last = 0
        self._flushed_at = time.monotonic()
        self._closed = False

    def add_topic(self, topic: str, type_name: str, qos: str | None = None) -> None:
        if topic in self._channels:
            return
        schema = self._schemas.get(type_name)
        if schema is None:
            schema = self._writer.register_schema(type_name, "ros2msg", full_definition(type_name).encode())
            self._schemas[type_name] = schema
        self._qos[topic] = qos or qos_yaml()
        self._channels[topic] = self._writer.register_channel(
            topic, "cdr", schema, metadata={"offered_qos_profiles": self._qos[topic]}
        )
        self._types[topic] = type_name

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        """One serialized (CDR) message; times in nanoseconds since the epoch."""
        channel = self._channels.get(topic)
        if channel is None:
            raise LogError(f"topic {topic!r} was not added to the recording")
        self._writer.add_message(channel, log_time, data, publish_time if publish_time is not None else log_time,
                                 sequence=self.counts[topic])
        self.counts[topic] += 1
        self._first = log_time if not self._first else min(self._first, log_time)
        self._last = max(self._last, log_time)
        self.maybe_flush()

    def maybe_flush(self) -> None:
        if time.monotonic() - self._flushed_at >= self.flush_period:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and push everything to the operating system."""
        self._writer.flush()
        self._flushed_at = time.monotonic()

    def add_run_metadata(self, config: dict[str, Any], seed: int) -> None:
        self._writer.add_metadata(ADRL_METADATA, {"config": json.dumps(config, sort_keys=True), "seed": str(seed)})

    def close(self) -> dict[str, int]:
        """Write the rosbag2 metadata record, the summary and the footer; then <file>.counts.json
        (messages per topic, for the no-loss check against what was published)."""
        if not self._closed:
            self._closed = True
            self._writer.add_metadata(ROSBAG2_METADATA, {"serialized_metadata": self._rosbag2_metadata()})
            self._writer.finish()
            self._file.close()
            self.path.with_suffix(RECORDED_COUNTS_SUFFIX).write_text(json.dumps(dict(self.counts), indent=1, sort_keys=True))
        return dict(self.counts)

    def _rosbag2_metadata(self) -> str:
        duration = max(0, self._last - self._first)
        info = {"rosbag2_bagfile_information": {
            "version": 9, "storage_identifier": "mcap", "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": self._first},
            "message_count": sum(self.counts.values()),
            "topics_with_message_count": [
                {"topic_metadata": {"name": topic, "type": self._types[topic], "serialization_format": "cdr",
                                    "offered_qos_profiles": self._qos[topic], "type_description_hash": ""},
                 "message_count": self.counts[topic]}
                for topic in self._channels
            ],
            "compression_format": "", "compression_mode": "", "relative_file_paths": [self.path.name],
            "files": [{"path": self.path.name, "starting_time": {"nanoseconds_since_epoch": self._first},
                       "duration": {"nanoseconds": duration}, "message_count": sum(self.counts.values())}],
            "custom_data": {}, "ros_distro": "jazzy",
        }}
        return yaml.safe_dump(info, sort_keys=False)
