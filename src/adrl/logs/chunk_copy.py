"""A recording's first messages copied chunk by chunk, as bytes (docs/design.md, "Faults and restarts").

A run going on from a checkpoint keeps each topic's first n messages of the recording it had. The checkpoint
flushed the recording, so those messages fill whole chunks; each such chunk and its message indexes are
copied here without being decoded, and the copy stops at the first chunk that holds a message past the cut
(or is cut itself): from there ``McapRecorder.copy_from`` goes on message by message. Copying every message
through mcap's reader and writer ran at ~2 MB of recording a second, so a restart half an hour into a run
took longer than an agent waits to register (scripts/soak found it); whole chunks copy at the disk's speed,
after one pass of zstd over them to find their channels and count their messages.

MCAP's layout (https://mcap.dev/spec): a record is an opcode byte, a little-endian u64 length and that many
bytes; a chunk holds the schema, channel and message records its messages need, compressed, and is
followed by one message index record per channel in it.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from io import BytesIO
from typing import IO, TYPE_CHECKING

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.records import Channel, Opcode, Schema

if TYPE_CHECKING:
    from .recorder import McapRecorder

MAGIC_LENGTH = 8
RECORD_HEAD = struct.Struct("<BQ")
CHUNK_HEAD = struct.Struct("<QQQI")
"""A chunk's message start and end times, its records' uncompressed size and CRC (then the compression)."""


@dataclass
class CopiedChunk:
    """One chunk of the source: its bytes as they are, and what a chunk index and the statistics need."""

    raw: bytes
    start_time: int
    end_time: int
    compression: str
    compressed_size: int
    uncompressed_size: int
    messages: dict[int, int]
    """Messages per channel id."""
    indexes: list[tuple[int, bytes]] = field(default_factory=list)
    """Its message index records, (channel id, the record's bytes), in the source's order."""


def _read_record(handle: IO[bytes]) -> tuple[int, bytes] | None:
    """The next whole record (opcode, body); None at the end of the file or at a record a crash cut."""
    head = handle.read(RECORD_HEAD.size)
    if len(head) < RECORD_HEAD.size:
        return None
    opcode, length = RECORD_HEAD.unpack(head)
    body = handle.read(length)
    return (opcode, body) if len(body) == length else None


def _chunk(body: bytes) -> tuple[CopiedChunk, list[Schema | Channel]] | None:
    """A chunk record's body read: the chunk, and the schema and channel records it holds, in order; None
    for a compression this copy does not read (the message-by-message copy reads it)."""
    start, end, size, _ = CHUNK_HEAD.unpack_from(body)
    (name_length,) = struct.unpack_from("<I", body, CHUNK_HEAD.size)
    at = CHUNK_HEAD.size + 4
    compression = body[at:at + name_length].decode()
    at += name_length
    (records_length,) = struct.unpack_from("<Q", body, at)
    records = body[at + 8:at + 8 + records_length]
    if compression == "zstd":
        records = zstandard.ZstdDecompressor().decompress(records, max_output_size=size)
    elif compression:
        return None
    messages: dict[int, int] = {}
    found: list[Schema | Channel] = []
    offset, end_of_records = 0, len(records)
    while offset < end_of_records:
        opcode, length = RECORD_HEAD.unpack_from(records, offset)
        offset += RECORD_HEAD.size
        if opcode == Opcode.MESSAGE:
            (channel,) = struct.unpack_from("<H", records, offset)
            messages[channel] = messages.get(channel, 0) + 1
        elif opcode == Opcode.SCHEMA:
            found.append(Schema.read(ReadDataStream(BytesIO(records[offset:offset + length]))))
        elif opcode == Opcode.CHANNEL:
            found.append(Channel.read(ReadDataStream(BytesIO(records[offset:offset + length]))))
        offset += length
    raw = RECORD_HEAD.pack(Opcode.CHUNK, len(body)) + body
    return CopiedChunk(raw, start, end, compression, records_length, size, messages), found


def copy_whole_chunks(handle: IO[bytes], recorder: McapRecorder,
                      counts: dict[str, int]) -> tuple[dict[int, str], dict[int, str]]:
    """Copy into ``recorder`` the source's chunks (at ``handle``, a file open from its start) whose messages all
    fall within ``counts`` (messages per topic to keep); leave ``handle`` at the first record not copied.
    Returns the source's topics and type names by channel and schema id seen so far (the message-by-message
    copy goes on with them)."""
    handle.read(MAGIC_LENGTH)
    topics: dict[int, str] = {}
    types: dict[int, str] = {}
    pending: CopiedChunk | None = None
    while True:
        at = handle.tell()
        record = _read_record(handle)
        if pending is not None and (record is None or record[0] != Opcode.MESSAGE_INDEX):
            recorder.append_chunk(pending, topics)
            pending = None
        if record is None:
            handle.seek(at)
            return topics, types
        opcode, body = record
        if opcode == Opcode.MESSAGE_INDEX and pending is not None:
            pending.indexes.append((struct.unpack_from("<H", body)[0], RECORD_HEAD.pack(opcode, len(body)) + body))
            continue
        if opcode == Opcode.HEADER or opcode == Opcode.METADATA:
            continue  # the new file has its own header and the run's metadata
        read = _chunk(body) if opcode == Opcode.CHUNK else None
        if read is None or not _fits(read, topics, recorder, counts):
            handle.seek(at)
            return topics, types
        types.update({s.id: s.name for s in read[1] if isinstance(s, Schema)})
        pending = read[0]


def _fits(read: tuple[CopiedChunk, list[Schema | Channel]], topics: dict[int, str], recorder: McapRecorder,
          counts: dict[str, int]) -> bool:
    """Whether the chunk may be copied whole: every message of it is one to keep, and its new schemas and
    channels take the same ids in the copy (they are registered there, in order, when it may)."""
    chunk, found = read
    channels = {c.id: c.topic for c in found if isinstance(c, Channel)}
    left = dict(counts)
    for topic, n in recorder.counts.items():
        left[topic] = left.get(topic, 0) - n
    for channel, n in chunk.messages.items():
        named = topics.get(channel, channels.get(channel))
        if named is None or left.get(named, 0) < n:
            return False
    if not recorder.adopt(found):
        return False
    topics.update(channels)
    return True
