"""The checkpoint file: one format for in-process experiments and distributed runs.

A one-line JSON header (format, version, the configuration's hash, what the file holds, the payload's
length and SHA-256) and a pickled payload. Written atomically: a temporary file, fsync, rename, fsync of
the folder. Read back only whole and verified: a truncated, corrupt, other-configuration or other-version
file is refused with one line naming it and why (CheckpointRefused); callers then use an older one. The
checksum catches accidents, not attacks: load checkpoints only from run folders you trust (they are pickles).

Objects that must not travel in a checkpoint (a node's oracle client, its ROS handles) are named in
``externals``: they are written as references and the loader's own objects take their place.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import pickle
from pathlib import Path
from typing import Any

from .json_files import dumps

FORMAT = "adrl-checkpoint"
VERSION = 1


class CheckpointRefused(Exception):
    """A checkpoint file that must not be used; the message says which and why, in one line."""


def config_hash(config_json: str) -> str:
    return hashlib.sha256(config_json.encode()).hexdigest()[:16]


class _Pickler(pickle.Pickler):
    def __init__(self, file: io.BytesIO, externals: dict[str, Any]) -> None:
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        self._ids = {id(obj): name for name, obj in externals.items()}

    def persistent_id(self, obj: Any) -> str | None:
        return self._ids.get(id(obj))


class _Unpickler(pickle.Unpickler):
    def __init__(self, file: io.BytesIO, externals: dict[str, Any]) -> None:
        super().__init__(file)
        self._externals = externals

    def persistent_load(self, pid: Any) -> Any:
        if pid not in self._externals:
            raise pickle.UnpicklingError(f"the checkpoint refers to {pid!r}, which the loader does not provide")
        return self._externals[pid]


def write_checkpoint(path: Path, fields: dict[str, Any], payload: Any, externals: dict[str, Any] | None = None) -> int:
    """Write ``payload`` with a header of ``fields`` (plus format, version, length and checksum); its size."""
    buffer = io.BytesIO()
    _Pickler(buffer, externals or {}).dump(payload)
    data = buffer.getvalue()
    header = {**fields, "format": FORMAT, "version": VERSION, "bytes": len(data),
              "sha256": hashlib.sha256(data).hexdigest()}
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(path.name + ".tmp")
    with open(temporary, "wb") as handle:
        handle.write(dumps(header, sort_keys=True).encode() + b"\n" + data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(temporary, path)
    directory = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(directory)
    finally:
        os.close(directory)
    return len(data)


def read_checkpoint(path: Path, expect: dict[str, Any], externals: dict[str, Any] | None = None,
                    unpickle: bool = True) -> tuple[dict[str, Any], Any]:
    """The header and payload of ``path``, whose header must hold ``expect`` (the configuration's hash,
    what it is of); CheckpointRefused naming the file and the reason otherwise. Without ``unpickle`` the
    payload is verified (length, checksum) but not loaded (None)."""
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise CheckpointRefused(f"checkpoint {path} refused: unreadable ({err.strerror})") from None
    line, _, data = raw.partition(b"\n")
    try:
        header = json.loads(line)
        if not isinstance(header, dict) or header.get("format") != FORMAT:
            raise ValueError
    except ValueError:
        raise CheckpointRefused(f"checkpoint {path} refused: not an adrl checkpoint (its first line is not the "
                                f"{FORMAT} header)") from None
    if header.get("version") != VERSION:
        raise CheckpointRefused(f"checkpoint {path} refused: version {header.get('version')!r}, this adrl reads "
                                f"version {VERSION}")
    for key, value in expect.items():
        if header.get(key) != value:
            what = "written for another configuration" if key == "config" else f"its {key} is {header.get(key)!r}"
            raise CheckpointRefused(f"checkpoint {path} refused: {what}, expected {value!r}")
    if len(data) != header.get("bytes"):
        raise CheckpointRefused(f"checkpoint {path} refused: truncated ({len(data)} of {header.get('bytes')} "
                                f"payload bytes)")
    if hashlib.sha256(data).hexdigest() != header.get("sha256"):
        raise CheckpointRefused(f"checkpoint {path} refused: corrupt (its payload does not match its SHA-256)")
    if not unpickle:
        return header, None
    try:
        payload = _Unpickler(io.BytesIO(data), externals or {}).load()
    except Exception as err:  # a payload that passed the checksum but not unpickling: another adrl's classes
        raise CheckpointRefused(f"checkpoint {path} refused: unreadable payload ({type(err).__name__})") from None
    return header, payload
