"""Read adrl's MCAP files: info, episode summaries, the run record, and repair after a crash.

Every failure is a LogError with one line saying what is wrong and what was
expected: a missing file, a file that is not MCAP, a truncated file (a crash
before the summary was written: ``adrl repair`` fixes it), or an MCAP file
that is not an adrl run.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from mcap_ros2.decoder import DecoderFactory

from ..errors import LogError
from ..names import EPISODE_TOPIC
from ..worlds.environment import METRIC_FIELDS, EpisodeMetrics
from . import rosbag2
from .recorder import ADRL_METADATA

MAGIC = b"\x89MCAP0\r\n"


def describe(err: BaseException) -> str:
    """An exception in a few words: its type, and its text when it has one."""
    text = str(err).strip()
    return f"{type(err).__name__}: {text}" if text else type(err).__name__


def check_file(path: Path) -> None:
    """Refuse a missing or non-MCAP file; report a truncated one."""
    if not path.exists():
        raise LogError(f"{path}: no such file (expected an MCAP file written by adrl, e.g. runs/.../run.mcap)")
    if path.is_dir():
        candidates = sorted(path.glob("*.mcap"))
        raise LogError(f"{path} is a folder; pass its MCAP file" + (f", e.g. {candidates[0]}" if candidates else ""))
    with open(path, "rb") as handle:
        head = handle.read(8)
        handle.seek(0, 2)
        size = handle.tell()
        handle.seek(max(0, size - 8))
        tail = handle.read(8)
    if head != MAGIC:
        raise LogError(f"{path}: not an MCAP file (it does not start with the MCAP magic bytes)")
    if tail != MAGIC:
        raise LogError(f"{path}: truncated MCAP file (no footer; the recording was killed?). "
                       f"Run 'adrl repair {path}' to keep what was recorded")


@dataclass
class LogInfo:
    """What ``adrl info`` shows."""

    path: Path
    profile: str
    topics: dict[str, tuple[str, int]]
    """topic -> (type, message count)"""
    start_ns: int
    end_ns: int
    run: dict[str, Any] = field(default_factory=dict)
    seed: int | None = None

    @property
    def duration_s(self) -> float:
        return max(0, self.end_ns - self.start_ns) / 1e9

    @property
    def message_count(self) -> int:
        return sum(n for _, n in self.topics.values())


def read_info(path: str | Path) -> LogInfo:
    path = Path(path)
    check_file(path)
    try:
        with open(path, "rb") as handle:
            reader = make_reader(handle)
            header = reader.get_header()
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                raise LogError(f"{path}: the MCAP file has no summary; run 'adrl repair {path}'")
            stats = summary.statistics
            schemas = summary.schemas
            topics = {
                channel.topic: (schemas[channel.schema_id].name if channel.schema_id in schemas else "?",
                                stats.channel_message_counts.get(channel.id, 0))
                for channel in summary.channels.values()
            }
            run, seed = run_record(reader.iter_metadata())
    except McapError as err:
        raise LogError(f"{path}: unreadable MCAP file ({describe(err)})") from err
    if header.profile != "ros2":
        raise LogError(f"{path}: MCAP profile {header.profile!r}; expected 'ros2' (an adrl recording)")
    if not run:
        raise LogError(f"{path}: an MCAP file, but not an adrl run (no '{ADRL_METADATA}' metadata record)")
    return LogInfo(path, header.profile, topics, stats.message_start_time, stats.message_end_time, run, seed)


def run_record(metadata: Iterator[Metadata]) -> tuple[dict[str, Any], int | None]:
    for record in metadata:
        if record.name == ADRL_METADATA:
            return json.loads(record.metadata.get("config", "{}")), int(record.metadata.get("seed", "0"))
    return {}, None


def format_info(info: LogInfo) -> str:
    def stamp(ns: int) -> str:
        when = datetime.fromtimestamp(ns / 1e9, tz=UTC)
        seconds, fraction = divmod(ns, 1_000_000_000)
        return f"{when:%b %d %Y %H:%M:%S}.{fraction:09d} UTC ({seconds}.{fraction:09d})"

    size = info.path.stat().st_size
    lines = [
        f"Files:             {info.path}",
        f"Bag size:          {size / 2**20:.1f} MiB ({size} bytes)",
        "Storage id:        mcap",
        f"Profile:           {info.profile}",
        "ROS Distro:        jazzy",
        f"Duration:          {info.duration_s:.9f}s",
        f"Start:             {stamp(info.start_ns)}",
        f"End:               {stamp(info.end_ns)}",
        f"Messages:          {info.message_count}",
        "Topic information:",
    ]
    width = max(len(t) for t in info.topics) if info.topics else 0
    for topic, (type_name, count) in sorted(info.topics.items()):
        lines.append(f"  Topic: {topic:<{width}} | Type: {type_name} | Count: {count} | Serialization Format: cdr")
    lines.append(f"Run (seed {info.seed}):")
    lines.append("  " + json.dumps(info.run, sort_keys=True))
    return "\n".join(lines)


def read_episodes(path: str | Path) -> list[EpisodeMetrics]:
    """The EpisodeSummary messages of a log, in episode order."""
    path = Path(path)
    read_info(path)
    result = []
    with open(path, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        for _, _, _, msg in reader.iter_decoded_messages(topics=[EPISODE_TOPIC]):
            # a log from before a field existed (the greedy path) reads as the field's default
            result.append(EpisodeMetrics(**{name: getattr(msg, name) for name in METRIC_FIELDS if hasattr(msg, name)}))
    result.sort(key=lambda m: m.episode)
    return result


@dataclass
class RepairReport:
    source: Path
    output: Path
    kept: Counter[str]
    complete: bool
    """True when the source ended cleanly (nothing was cut)."""
    error: str = ""

    def __str__(self) -> str:
        kept = ", ".join(f"{t}: {n}" for t, n in sorted(self.kept.items()))
        state = "the file was complete" if self.complete else f"the file was cut ({self.error})"
        return f"kept {sum(self.kept.values())} messages ({kept}); {state}; wrote {self.output}"


def repair(source: str | Path, output: str | Path | None = None) -> RepairReport:
    """Copy every complete record of a (possibly truncated) MCAP file into a new, finished file."""
    source = Path(source)
    if not source.exists():
        raise LogError(f"{source}: no such file (expected an MCAP file to repair)")
    if source.is_dir():
        candidates = sorted(source.glob("*.mcap"))
        raise LogError(f"{source} is a folder; pass the MCAP file to repair"
                       + (f", e.g. {candidates[0]}" if candidates else " (it holds none)"))
    with open(source, "rb") as handle:
        if handle.read(8) != MAGIC:
            raise LogError(f"{source}: not an MCAP file (it does not start with the MCAP magic bytes)")
    output = Path(output) if output else source.with_name(source.stem + ".repaired.mcap")
    if output.resolve() == source.resolve():
        raise LogError("the repaired file must not overwrite the source; choose another output")
    kept: Counter[str] = Counter()
    complete, error = True, ""
    schemas: dict[int, int] = {}
    channels: dict[int, int] = {}
    topics: dict[int, str] = {}
    profile = "ros2"
    types: dict[int, str] = {}
    channel_types: dict[int, str] = {}
    qos: dict[int, str] = {}
    first = last = 0
    try:
        dst = open(output, "wb")  # noqa: SIM115 - held open beyond this block, closed by its owner
    except OSError as err:
        raise LogError(f"cannot write the repaired file {output}: {err.strerror}") from err
    with open(source, "rb") as src, dst:
        writer = Writer(dst, compression=CompressionType.ZSTD)
        started = False
        try:
            for record in StreamReader(src, skip_magic=False, emit_chunks=False).records:
                if not started:
                    profile = getattr(record, "profile", profile)
                    writer.start(profile=profile, library="adrl repair")
                    started = True
                if isinstance(record, Schema) and record.id not in schemas:
                    schemas[record.id] = writer.register_schema(record.name, record.encoding, record.data)
                    types[record.id] = record.name
                elif isinstance(record, Channel) and record.id not in channels:
                    channels[record.id] = writer.register_channel(record.topic, record.message_encoding,
                                                                  schemas.get(record.schema_id, 0), record.metadata)
                    topics[record.id] = record.topic
                    channel_types[record.id] = types.get(record.schema_id, "")
                    qos[record.id] = record.metadata.get("offered_qos_profiles", "")
                elif isinstance(record, Message) and record.channel_id in channels:
                    writer.add_message(channels[record.channel_id], record.log_time, record.data,
                                       record.publish_time, record.sequence)
                    kept[topics[record.channel_id]] += 1
                    first = record.log_time if not first else min(first, record.log_time)
                    last = max(last, record.log_time)
                elif isinstance(record, Metadata) and record.name != rosbag2.RECORD_NAME:
                    writer.add_metadata(record.name, record.metadata)
        except Exception as err:
            complete, error = False, describe(err)
        if not started:
            writer.start(profile=profile, library="adrl repair")
        # the rosbag2 record of what was kept (a cut file never got one; a complete one's is rebuilt)
        bag = [rosbag2.TopicRecord(topics[c], channel_types[c], qos[c], rosbag2.type_hash(channel_types[c]),
                                   kept[topics[c]]) for c in channels]
        writer.add_metadata(rosbag2.RECORD_NAME, {"serialized_metadata": rosbag2.record_text(
            rosbag2.bag_metadata(output.name, bag, first, last))})
        writer.finish()
    if not kept:
        raise LogError(f"{source}: no complete message could be recovered ({error or 'the file holds none'}); "
                       f"wrote an empty {output}")
    return RepairReport(source, output, kept, complete, error)


def count_messages(path: str | Path) -> dict[str, int]:
    """Messages per topic, counted by reading every message back (not from the file's statistics or any
    writer's counter): the evidence of the no-loss check."""
    path = Path(path)
    read_info(path)
    with open(path, "rb") as handle:
        counts = Counter(channel.topic for _, channel, _ in make_reader(handle).iter_messages(log_time_order=False))
    return dict(counts)


def iter_raw(path: str | Path, topics: set[str] | None = None) -> Iterator[tuple[str, str, int, int, bytes]]:
    """(topic, type, log time, publish time, CDR bytes) of every message, in log-time order."""
    path = Path(path)
    read_info(path)
    with open(path, "rb") as handle:
        reader = make_reader(handle)
        for schema, channel, message in reader.iter_messages(topics=sorted(topics) if topics else None,
                                                             log_time_order=True):
            yield (channel.topic, schema.name if schema else "", message.log_time, message.publish_time,
                   message.data)
