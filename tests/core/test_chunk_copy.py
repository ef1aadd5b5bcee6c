"""A restart's copy of the recording (adrl/logs/chunk_copy.py, McapRecorder.copy_from): each topic's first n
messages, whole chunks copied as bytes, the rest message by message, and a file every reader reads whole."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message
from mcap.stream_reader import StreamReader

from adrl.logs.reader import count_messages
from adrl.logs.recorder import McapRecorder

TOPICS = {"/adrl/state": "adrl_interfaces/msg/StepState", "/clock": "rosgraph_msgs/msg/Clock",
          "/adrl/episode": "adrl_interfaces/msg/EpisodeSummary"}


def write_run(path: Path, steps: int, flush_every: int, late_topic_at: int) -> list[dict[str, int]]:
    """A recording cut as SIGKILL leaves it (no summary, no footer); each flush's counts, as a checkpoint keeps."""
    recorder = McapRecorder(path, flush_period=3600.0)
    marks = []
    for topic in ("/adrl/state", "/clock"):
        recorder.add_topic(topic, TOPICS[topic])
    for step in range(steps):
        if step == late_topic_at:
            recorder.add_topic("/adrl/episode", TOPICS["/adrl/episode"])
        recorder.write("/adrl/state", step.to_bytes(4, "little") * 8, 1_000 + 10 * step)
        recorder.write("/clock", step.to_bytes(4, "little"), 1_001 + 10 * step)
        if step >= late_topic_at and step % 7 == 0:
            recorder.write("/adrl/episode", b"e" + step.to_bytes(4, "little"), 1_002 + 10 * step)
        if step % flush_every == flush_every - 1:
            recorder.flush()
            marks.append(dict(recorder.counts))
    recorder._file.flush()  # killed: what the operating system has is what stays
    return marks


def messages(path: Path) -> list[tuple[str, int, int, bytes, int]]:
    """Every message of a recording in file order, by streaming it (no index needed)."""
    topics: dict[int, str] = {}
    found = []
    with open(path, "rb") as handle:
        try:
            for record in StreamReader(handle, skip_magic=False, emit_chunks=False).records:
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, Message):
                    found.append((topics[record.channel_id], record.log_time, record.publish_time, record.data,
                                  record.sequence))
        except Exception:  # a cut file ends mid-record
            pass
    return found


def first_of_each(found: list, counts: dict[str, int]) -> list:
    seen: dict[str, int] = {}
    kept = []
    for message in found:
        seen[message[0]] = seen.get(message[0], 0) + 1
        if seen[message[0]] <= counts.get(message[0], 0):
            kept.append(message)
    return kept


GOING_ON = [("/clock", 10**9 + k, 10**9 + k, b"after", k) for k in range(5)]
"""What the run records after the copy (the sequence numbers here are placeholders, set below)."""


def copied(source: Path, counts: dict[str, int], out: Path) -> Path:
    """The restarted environment's recording: the copy, then the run going on."""
    recorder = McapRecorder(out)
    recorder.add_run_metadata({"task": "box-pushing"}, 0)  # as the restarted environment's RunLog does first
    recorder.copy_from(source, counts)
    for topic, log_time, _, data, _ in GOING_ON:
        recorder.write(topic, data, log_time)
    recorder.close()
    return out


def going_on(counts: dict[str, int]) -> list[tuple[str, int, int, bytes, int]]:
    return [(topic, t, p, data, counts["/clock"] + k) for k, (topic, t, p, data, _) in enumerate(GOING_ON)]


def indexed(path: Path) -> list[tuple[str, int, int, bytes, int]]:
    """The messages through the summary's chunk indexes, as indexed readers (ros2 bag, Foxglove) find them."""
    with open(path, "rb") as handle:
        return [(channel.topic, m.log_time, m.publish_time, m.data, m.sequence)
                for _, channel, m in make_reader(handle).iter_messages(log_time_order=False)]


@pytest.mark.parametrize("mark", [0, 3, 11])
def test_a_copy_at_a_checkpoint_holds_exactly_each_topics_first_messages(tmp_path: Path, mark: int):
    source = tmp_path / "killed.mcap"
    marks = write_run(source, steps=1200, flush_every=100, late_topic_at=420)
    counts = marks[mark]
    copy = copied(source, counts, tmp_path / "copy" / "run.mcap")
    expected = first_of_each(messages(source), counts) + going_on(counts)
    assert messages(copy) == expected
    assert sorted(indexed(copy)) == sorted(expected), "the chunk indexes find every message, once"
    assert count_messages(copy) == {topic: n + 5 * (topic == "/clock") for topic, n in counts.items() if n}
    from rosbags.rosbag2 import Reader

    with Reader(copy.parent) as bag:
        assert sum(1 for _ in bag.messages()) == len(expected), "rosbag2's layout, read by a rosbag2 reader"


def chunk_bytes(path: Path) -> list[bytes]:
    """Each chunk's compressed records, in file order (a cut file up to its cut)."""
    found = []
    with open(path, "rb") as handle:
        try:
            for record in StreamReader(handle, skip_magic=False, emit_chunks=True).records:
                if isinstance(record, Chunk):
                    found.append(record.data)
        except EndOfFile:
            pass
    return found


def test_whole_chunks_are_copied_as_bytes(tmp_path: Path):
    source = tmp_path / "killed.mcap"
    counts = write_run(source, steps=1200, flush_every=100, late_topic_at=420)[6]
    copy = copied(source, counts, tmp_path / "copy" / "run.mcap")
    kept = chunk_bytes(copy)
    assert len(chunk_bytes(source)) == 12 and len(kept) == 8, "seven copied, one of the run going on"
    assert kept[:7] == chunk_bytes(source)[:7], "the first seven chunks, their compressed bytes unchanged"


def test_a_cut_inside_a_chunk_goes_on_message_by_message(tmp_path: Path):
    source = tmp_path / "killed.mcap"
    marks = write_run(source, steps=1200, flush_every=100, late_topic_at=420)
    counts = {topic: n - 13 if n > 13 else n for topic, n in marks[8].items()}
    copy = copied(source, counts, tmp_path / "copy" / "run.mcap")
    expected = first_of_each(messages(source), counts) + going_on(counts)
    assert messages(copy) == expected
    assert sorted(indexed(copy)) == sorted(expected)


def test_a_source_holding_too_few_messages_is_refused_in_one_line(tmp_path: Path):
    source = tmp_path / "killed.mcap"
    marks = write_run(source, steps=300, flush_every=100, late_topic_at=120)
    counts = {topic: n + 500 for topic, n in marks[-1].items()}
    with pytest.raises(Exception, match="holds fewer messages than the checkpoint recorded"):
        copied(source, counts, tmp_path / "copy" / "run.mcap")
