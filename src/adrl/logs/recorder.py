"""Write runs to MCAP in rosbag2's layout, from CDR bytes; no ROS needed.

rosbag2 layout: profile ``ros2``; one schema per type with encoding
``ros2msg`` and the full definition (dependencies concatenated); channels
with message encoding ``cdr``, ``offered_qos_profiles`` and ``topic_type_hash``
metadata; the ``rosbag2`` metadata record written at close, and metadata.yaml
beside the file (``rosbag2.py``); log and publish times in nanoseconds.

Crash safety: the writer closes its chunk and flushes the file at least every
``flush_period`` seconds (and whenever a chunk fills), so after SIGKILL the file
holds every chunk completed up to then: at most about one flush period is lost,
and ``repair`` rebuilds the summary of what survived.
"""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path
from typing import IO, Any

from mcap.records import Channel, ChunkIndex, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from ..errors import LogError
from ..json_files import dumps
from ..msgdefs import full_definition
from .chunk_copy import CopiedChunk, copy_whole_chunks
from .rosbag2 import RECORD_NAME, TopicRecord, bag_metadata, qos_yaml, record_text, type_hash, write_bag_directory_file

__all__ = ["ADRL_METADATA", "FLUSH_PERIOD", "McapRecorder", "qos_yaml"]

ADRL_METADATA = "adrl_run"
"""Name of the metadata record that holds the run's configuration and seed."""
FLUSH_PERIOD = 0.5
"""Seconds between chunk flushes of a recording when none is given: at most about this much is lost on SIGKILL
(the env node's and the standalone recorder's flush_period)."""


class McapRecorder:
    """An MCAP file being written; one channel per topic."""

    def __init__(self, path: str | Path, flush_period: float = FLUSH_PERIOD, chunk_size: int = 256 * 1024) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.flush_period = flush_period
        self._file: IO[bytes] = open(self.path, "wb")  # noqa: SIM115 - held open beyond this block, closed by its owner
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="adrl")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._types: dict[str, str] = {}
        self._qos: dict[str, str] = {}
        self.counts: Counter[str] = Counter()
        self._first = self._last = 0
        self._flushed_at = time.monotonic()
        self._flush_due = time.time_ns() + int(flush_period * 1e9)
        """Wall-clock ns from which a write checks whether a flush is due (log times are wall-clock)."""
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
            topic, "cdr", schema,
            metadata={"offered_qos_profiles": self._qos[topic], "topic_type_hash": type_hash(type_name)},
        )
        self._types[topic] = type_name

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        """One serialized (CDR) message; times in nanoseconds since the epoch. On the run's critical path:
        kept to the writer's own work plus a few comparisons."""
        channel = self._channels.get(topic)
        if channel is None:
            raise LogError(f"topic {topic!r} was not added to the recording")
        sequence = self.counts[topic]
        self._writer.add_message(channel, log_time, data, log_time if publish_time is None else publish_time,
                                 sequence=sequence)
        self.counts[topic] = sequence + 1
        if log_time < self._first or not self._first:
            self._first = log_time
        if log_time > self._last:
            self._last = log_time
        if log_time >= self._flush_due:
            self.maybe_flush()

    def maybe_flush(self) -> None:
        if time.monotonic() - self._flushed_at >= self.flush_period:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and push everything to the operating system."""
        self._writer.flush()
        self._flushed_at = time.monotonic()
        self._flush_due = time.time_ns() + int(self.flush_period * 1e9)

    def copy_from(self, source: Path, counts: dict[str, int]) -> None:
        """Each topic's first ``counts[topic]`` messages of ``source`` (a recording a crash cut, or a whole one),
        written here with their own times and sequence numbers: a run that goes on from a checkpoint keeps
        every message before it once, and none after it (docs/design.md, "Faults and restarts"). Whole chunks
        are copied as bytes (adrl/logs/chunk_copy.py); from the first that holds a message past the cut,
        message by message."""
        with open(source, "rb") as handle:
            topics, types = copy_whole_chunks(handle, self, counts)
            try:
                for record in StreamReader(handle, skip_magic=True, emit_chunks=False).records:
                    if isinstance(record, Schema):
                        types[record.id] = record.name
                    elif isinstance(record, Channel) and record.topic in counts:
                        topics[record.id] = record.topic
                        self.add_topic(record.topic, types.get(record.schema_id, ""),
                                       record.metadata.get("offered_qos_profiles"))
                    elif isinstance(record, Message) and record.channel_id in topics:
                        topic = topics[record.channel_id]
                        if self.counts[topic] < counts[topic]:
                            self.write(topic, record.data, record.log_time, record.publish_time)
            except Exception:
                pass
        short = {topic: n - self.counts[topic] for topic, n in counts.items() if self.counts[topic] < n}
        if short:
            raise LogError(f"{source} holds fewer messages than the checkpoint recorded ({short} missing); "
                           "the run cannot go on from that checkpoint with a whole recording")
        self.flush()

    def adopt(self, records: list[Schema | Channel]) -> bool:
        """Register a copied chunk's schemas and channels here under their ids in the source, when those are
        the ids they take here (the next free ones, in order); False, registering none, when one is not."""
        schemas, channels = len(self._schemas) + 1, len(self._channels) + 1
        for record in records:
            known = self._schemas if isinstance(record, Schema) else self._channels
            name = record.name if isinstance(record, Schema) else record.topic
            if name in known:
                if known[name] != record.id:
                    return False
            elif isinstance(record, Schema):
                schemas, ok = schemas + 1, record.id == schemas
                if not ok:
                    return False
            else:
                channels, ok = channels + 1, record.id == channels
                if not ok:
                    return False
        type_names = {schema_id: name for name, schema_id in self._schemas.items()}
        for record in records:
            if isinstance(record, Schema) and record.name not in self._schemas:
                self._schemas[record.name] = self._writer.register_schema(record.name, record.encoding, record.data)
                type_names[record.id] = record.name
            elif isinstance(record, Channel) and record.topic not in self._channels:
                self._channels[record.topic] = self._writer.register_channel(
                    record.topic, record.message_encoding, record.schema_id, record.metadata)
                self._types[record.topic] = type_names.get(record.schema_id, "")
                self._qos[record.topic] = record.metadata.get("offered_qos_profiles") or qos_yaml()
        return True

    def append_chunk(self, chunk: CopiedChunk, topics: dict[int, str]) -> None:
        """A copied chunk written as it is, with its message indexes, and the writer's chunk index and
        statistics told of it. mcap 1.6's Writer keeps those two private: this is the one place adrl reaches
        into it (mcap pinned in requirements/lock.txt; tests/core/test_chunk_copy.py reads the result back
        through mcap's indexed reader and rosbag2's own)."""
        self._writer.flush()  # the chunk in progress holds no message here: only the record buffer goes out
        start = self._file.tell()
        self._file.write(chunk.raw)
        offsets, at = {}, start + len(chunk.raw)
        for channel, raw in chunk.indexes:
            offsets[channel] = at
            self._file.write(raw)
            at += len(raw)
        writer: Any = self._writer
        writer._Writer__chunk_indices.append(ChunkIndex(
            message_start_time=chunk.start_time, message_end_time=chunk.end_time, chunk_start_offset=start,
            chunk_length=len(chunk.raw), message_index_offsets=offsets, message_index_length=at - start - len(chunk.raw),
            compression=chunk.compression, compressed_size=chunk.compressed_size,
            uncompressed_size=chunk.uncompressed_size))
        statistics = writer._Writer__statistics
        statistics.message_start_time = (chunk.start_time if statistics.message_count == 0
                                         else min(chunk.start_time, statistics.message_start_time))
        statistics.message_end_time = max(chunk.end_time, statistics.message_end_time)
        statistics.chunk_count += 1
        for channel, n in chunk.messages.items():
            statistics.channel_message_counts[channel] += n
            statistics.message_count += n
            self.counts[topics[channel]] += n
        self._first = chunk.start_time if not self._first else min(self._first, chunk.start_time)
        self._last = max(self._last, chunk.end_time)

    def add_run_metadata(self, config: dict[str, Any], seed: int) -> None:
        self._writer.add_metadata(ADRL_METADATA, {"config": dumps(config, sort_keys=True), "seed": str(seed)})

    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()  # also after an error: what was recorded stays readable

    def close(self) -> dict[str, int]:
        """Write the rosbag2 metadata record, the summary and the footer; returns the messages per topic."""
        if not self._closed:
            self._closed = True
            metadata = self._bag_metadata()
            self._writer.add_metadata(RECORD_NAME, {"serialized_metadata": record_text(metadata)})
            self._writer.finish()
            self._file.close()
            write_bag_directory_file(self.path, metadata)
        return dict(self.counts)

    def _bag_metadata(self) -> dict[str, Any]:
        topics = [TopicRecord(topic, self._types[topic], self._qos[topic], type_hash(self._types[topic]),
                              self.counts[topic]) for topic in self._channels]
        return bag_metadata(self.path.name, topics, self._first, self._last)
