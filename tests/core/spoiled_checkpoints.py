"""Checkpoint files spoiled each way a checkpoint can be bad, and the words each refusal must use."""

from __future__ import annotations

import json
from pathlib import Path


def spoil(path: Path, how: str) -> None:
    raw = path.read_bytes()
    line, _, data = raw.partition(b"\n")
    header = json.loads(line)
    if how == "truncated":
        path.write_bytes(raw[: len(raw) - 7])
    elif how == "corrupt":
        path.write_bytes(line + b"\n" + data[:-1] + bytes([data[-1] ^ 1]))
    elif how == "other configuration":
        path.write_bytes(json.dumps({**header, "config": "0" * 16}).encode() + b"\n" + data)
    elif how == "other version":
        path.write_bytes(json.dumps({**header, "version": 99}).encode() + b"\n" + data)
    elif how == "not a checkpoint":
        path.write_bytes(b"hello\n" + data)


REFUSALS = {"truncated": "truncated (", "corrupt": "corrupt (its payload does not match its SHA-256)",
            "other configuration": "written for another configuration", "other version": "version 99, this adrl reads",
            "not a checkpoint": "not an adrl checkpoint"}
