"""Fixed CDR layouts of adrl's per-step messages: written and read without per-field Python work.

The generic codec (rosbags, in ``adrl.messages``) builds a message object per
message; a step sends and reads the same few shapes thousands of times a
second, so these precompute each shape's struct (padding from CDR's alignment,
counted from the end of the 4-byte encapsulation header) and read only messages
of the common shape: anything else is NotPlain and goes to the generic decoder,
which accepts it or says what is wrong. Tests compare every layout with the
generic encoder and fuzz the readers against the generic decoder
(tests/core/test_views.py).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

from .names import MAP_FRAME

CDR_HEADER = b"\x00\x01\x00\x00"
"""The CDR encapsulation header of a little-endian message, as rclpy and rosbags write it."""
CLOCK = struct.Struct("<4siI")
STAMP = struct.Struct("<iI")
XY = struct.Struct("<dd")


class TfLayout:
    """The CDR bytes of a TFMessage with fixed (parent, child) frames: a template with the frame
    names, the padding and the identity rotations in place, and the offsets of what changes (the
    stamps and the x, y of each translation)."""

    def __init__(self, pairs: Sequence[tuple[str, str]]) -> None:
        body = bytearray(struct.pack("<I", len(pairs)))
        self.stamps: list[int] = []
        self.translations: list[int] = []

        def pad(size: int) -> None:
            body.extend(b"\x00" * (-len(body) % size))

        for parent, child in pairs:
            pad(4)
            self.stamps.append(4 + len(body))
            body.extend(bytes(8))
            for name in (parent, child):
                pad(4)
                text = name.encode() + b"\x00"
                body.extend(struct.pack("<I", len(text)) + text)
            pad(8)
            self.translations.append(4 + len(body))
            body.extend(struct.pack("<7d", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0))
        self.template = bytes(CDR_HEADER + body)

    def pack(self, sec: int, nanosec: int, transforms: Sequence[Any]) -> bytes:
        out = bytearray(self.template)
        for at, _ in zip(self.stamps, transforms, strict=False):
            STAMP.pack_into(out, at, sec, nanosec)
        for at, tr in zip(self.translations, transforms, strict=False):
            XY.pack_into(out, at, tr.x, tr.y)
        return bytes(out)


def cdr_struct(fields: Sequence[str]) -> struct.Struct:
    """A struct for a CDR message whose fields are struct codes ('I', 'i', 'd', '?'), 'S<n>' for a string
    of n bytes with its NUL (its length is a field), and '#<n>i' for a sequence of n int32 (its length
    too): the padding comes from CDR's alignment (to each field's size, from the end of the
    4-byte encapsulation header), so the bytes equal a generic encoder's."""
    return struct.Struct(_layout(fields)[0])


def cdr_offsets(fields: Sequence[str]) -> tuple[int, ...]:
    """Where each value of ``cdr_struct(fields)`` lies in the message (bytes from its start; the
    encapsulation header, value 0, at 0), for compiled code that reads or writes the bytes in place
    (adrl/kernels/wire.py)."""
    return _layout(fields)[1]


def _layout(fields: Sequence[str]) -> tuple[str, tuple[int, ...]]:
    """cdr_struct's format and cdr_offsets' offsets, from one walk over the fields."""
    fmt, offset, at = ["<4s"], 0, [0]

    def put(code: str, size: int, count: int = 1) -> None:
        nonlocal offset
        pad = -offset % size
        fmt.append(f"{pad}x{count if count != 1 else ''}{code}" if pad else f"{count if count != 1 else ''}{code}")
        at.extend(4 + offset + pad + size * i for i in range(count))
        offset += pad + size * count

    for field in fields:
        if field.startswith("S"):
            put("I", 4)
            n = int(field[1:])
            fmt.append(f"{n}s")
            at.append(4 + offset)
            offset += n
        elif field.startswith("#"):  # '#<n>i' (int32) or '#<n>B' (uint8)
            put("I", 4)
            n, code = int(field[1:-1]), field[-1]
            if n:
                put(code, struct.calcsize(code), n)
        else:
            put(field, struct.calcsize(field))
    return "".join(fmt), tuple(at)


FRAME = MAP_FRAME.encode() + b"\x00"


@lru_cache(maxsize=64)
def transition_struct(joint_values: int) -> struct.Struct:
    return cdr_struct(["i", "I", f"S{len(FRAME)}", "I", "I", "#2i", f"#{joint_values}i", "I", "d", "#2i", "?", "d",
                       "#2i"])


SUMMARY = cdr_struct(["i", "I", f"S{len(FRAME)}", "I", "d", "I", "Q", "Q", "d", "I", "?", "d", "b", "d"])
"""An EpisodeSummary in frame ``map``: sent once an episode, while the agents answer the next episode's
first state, so its packing is on that step's way."""


def plain_state_fields(joint_values: int, tag_bytes: int = 0) -> list[str]:
    """The one definition of a StepState that relays no discoveries (most steps), for the writer, the
    reader and the agent's compiled step; ``tag_bytes``: its agents' tags (adrl/auth/tags.py). Its bools
    are bytes ('B'): packed from True/False they are the same bytes, and read back anything but 0 or 1 is
    not plain."""
    return ["i", "I", f"S{len(FRAME)}", "I", "I", "#2i", "d", "B", "B", f"#{joint_values}i", "I", "I", "B",
            f"#{tag_bytes}B"]


def plain_answer_fields(agent_id_bytes: int, action_values: int, tag_bytes: int) -> list[str]:
    """The one definition of an ActionComponent that reports no discoveries (most answers)."""
    return ["i", "I", f"S{len(FRAME)}", f"S{agent_id_bytes}", "I", "I", f"#{action_values}i", "I",
            f"#{tag_bytes}B"]


@lru_cache(maxsize=64)
def plain_state_struct(joint_values: int, tag_bytes: int = 0) -> struct.Struct:
    return cdr_struct(plain_state_fields(joint_values, tag_bytes))


@lru_cache(maxsize=256)
def plain_answer_struct(agent_id_bytes: int, action_values: int, tag_bytes: int) -> struct.Struct:
    return cdr_struct(plain_answer_fields(agent_id_bytes, action_values, tag_bytes))


class NotPlain(Exception):
    """Bytes the fast readers leave to the generic decoder (which then accepts them or says what is wrong)."""


_STATE_HEAD = cdr_struct(plain_state_fields(0)[:10])
"""A StepState up to its joint action's length."""


def read_plain_state(raw: bytes) -> tuple[int, int, int, tuple[int, ...], float, bool, bool, tuple[int, ...], int,
                                          bool]:
    """(stamp ns, episode, step, state, reward, terminal, truncated, joint values, component length, greedy) of
    a StepState in frame ``map`` that relays no discoveries, in two unpacks (it is read at every step by
    every agent; its tags, if any, are checked by adrl/auth/tags.py on the raw bytes); NotPlain for anything
    else."""
    try:
        count = _STATE_HEAD.unpack_from(raw)[-1]
        if count * 4 > len(raw):
            raise NotPlain
        layout = plain_state_struct(count)  # up to the tags' length; the tags' bytes follow
        (header, sec, nanosec, frame_size, frame, episode, step, state_size, x, y, reward, terminal, truncated, _,
         *values) = layout.unpack_from(raw)
    except struct.error:
        raise NotPlain from None
    joint, (length, discoveries, greedy, tag_size) = tuple(values[:count]), values[count:]
    if (header[:2] != CDR_HEADER[:2] or frame_size != len(FRAME) or frame != FRAME or state_size != 2
            or discoveries or terminal > 1 or truncated > 1 or greedy > 1 or layout.size + tag_size > len(raw)
            or not _padding(raw, layout.size + tag_size)):
        raise NotPlain
    return (sec * 1_000_000_000 + nanosec, episode, step, (x, y), reward, bool(terminal), bool(truncated), joint,
            length, bool(greedy))


def _padding(raw: bytes, end: int) -> bool:
    """True when ``raw`` ends at ``end`` or in up to 3 zero bytes that pad it to a multiple of 4 (DDS
    delivers payloads padded so: every StepState an agent receives ends in them)."""
    rest = len(raw) - end
    return rest == 0 or (rest < 4 and len(raw) % 4 == 0 and not any(raw[end:]))


_ANSWER_HEAD = cdr_struct([*plain_answer_fields(0, 0, 0)[:3], "I"])
"""An ActionComponent up to its agent id's length."""


@lru_cache(maxsize=256)
def _plain_answer_head(agent_id_bytes: int) -> struct.Struct:
    """An ActionComponent up to its action's length."""
    return cdr_struct(plain_answer_fields(agent_id_bytes, 0, 0)[:7])


def read_plain_answer(raw: bytes) -> tuple[str, int, int, list[int]]:
    """(agent id, episode, step, action) of an ActionComponent in frame ``map`` that reports no discoveries
    (its tag, if any, is checked by adrl/auth/tags.py on the raw bytes), in three unpacks of
    precomputed layouts; NotPlain for anything else."""
    try:
        id_size = _ANSWER_HEAD.unpack_from(raw)[-1]
        if not 0 < id_size <= len(raw):
            raise NotPlain
        count = _plain_answer_head(id_size).unpack_from(raw)[-1]
        if count * 4 > len(raw):
            raise NotPlain
        layout = plain_answer_struct(id_size, count, 0)  # up to the tag's length; the tag's bytes follow
        header, _, _, frame_size, frame, _id_size_again, name, episode, step, _, *values = layout.unpack_from(raw)
    except struct.error:
        raise NotPlain from None
    action, (discoveries, tag_size) = values[:count], values[count:]
    if (header[:2] != CDR_HEADER[:2] or frame_size != len(FRAME) or frame != FRAME or name[-1:] != b"\x00"
            or discoveries or layout.size + tag_size > len(raw) or not _padding(raw, layout.size + tag_size)):
        raise NotPlain
    try:
        agent_id = name[:-1].decode()
    except UnicodeDecodeError:
        raise NotPlain from None
    return agent_id, episode, step, action
