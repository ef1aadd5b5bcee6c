"""Checkpoint files spoiled each way a checkpoint can be bad, and the words each refusal must use.

``key`` is the run's own: a spoiling that stands for a file this run could have written (another
configuration, another format) signs it again with it, so only the named fault is left to refuse."""

from __future__ import annotations

import hashlib
import hmac
import json
from pathlib import Path

OTHER_KEY = bytes(range(32))
"""Another run's key."""


def parts(path: Path) -> tuple[dict, bytes, bytes]:
    """A checkpoint's header, MAC line and payload."""
    line, _, rest = path.read_bytes().partition(b"\n")
    mac, _, data = rest.partition(b"\n")
    return json.loads(line), mac, data


def signed(header: dict, data: bytes, key: bytes) -> bytes:
    """A checkpoint file of ``header`` and ``data`` with a good MAC by ``key``."""
    line = json.dumps(header, sort_keys=True).encode()
    return line + b"\n" + hmac.new(key, line + b"\n" + data, hashlib.sha256).hexdigest().encode() + b"\n" + data


def spoil(path: Path, how: str, key: bytes) -> None:
    raw = path.read_bytes()
    header, mac, data = parts(path)
    line = raw.partition(b"\n")[0]
    if how == "truncated":
        path.write_bytes(raw[: len(raw) - 7])
    elif how == "corrupt":  # a flipped bit on disk
        path.write_bytes(line + b"\n" + mac + b"\n" + data[:-1] + bytes([data[-1] ^ 1]))
    elif how == "tampered payload":  # a changed payload with its SHA-256 made to match
        edited = data[:-1] + bytes([data[-1] ^ 1])
        header = {**header, "sha256": hashlib.sha256(edited).hexdigest()}
        path.write_bytes(json.dumps(header, sort_keys=True).encode() + b"\n" + mac + b"\n" + edited)
    elif how == "tampered header":
        path.write_bytes(json.dumps({**header, "episodes": header["episodes"] + 1000}, sort_keys=True).encode()
                         + b"\n" + mac + b"\n" + data)
    elif how == "another run's":
        path.write_bytes(signed(header, data, OTHER_KEY))
    elif how == "no MAC":
        path.write_bytes(line + b"\n" + data)
    elif how == "other configuration":
        path.write_bytes(signed({**header, "config": "0" * 16}, data, key))
    elif how == "other version":
        path.write_bytes(signed({**header, "version": 99}, data, key))
    elif how == "not a checkpoint":
        path.write_bytes(b"hello\n" + data)
    else:
        raise ValueError(how)


BAD_MAC = "its MAC does not match: tampered, or written with another run's key"
REFUSALS = {"truncated": "truncated (", "corrupt": f"{BAD_MAC}; corrupt too (its payload does not match its SHA-256)",
            "tampered payload": f"{BAD_MAC}", "tampered header": f"{BAD_MAC}", "another run's": f"{BAD_MAC}",
            "no MAC": "it has no MAC (its second line is not 64 hex digits)",
            "other configuration": "written for another configuration", "other version": "version 99, this adrl reads",
            "not a checkpoint": "not an adrl checkpoint"}
"""Each spoiling and the words of its refusal (a file of another code version stops a resume instead:
test_checkpoint_store.py, test_resume.py)."""
