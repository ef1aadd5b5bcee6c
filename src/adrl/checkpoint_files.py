"""The checkpoint file: one format for in-process experiments and distributed runs.

Three parts::

    {"bytes": ..., "code": {"adrl": "0.1.0", "commit": "..."}, "config": ..., "format": "adrl-checkpoint", ...}
    <64 hex digits: HMAC-SHA256, with the run's key, of the first line, its newline and the payload>
    <the pickled payload>

The first line is the header (sorted JSON: format, format version, the code version that wrote it, the
configuration's hash, what the file holds, the payload's length and SHA-256); the second is the MAC, over
the header's exact bytes and the payload, so no field and no payload byte can be changed, and no file of
another run (another key) swapped in, without the MAC failing. The key is the run's own: a run folder's
``run.key`` in-process (adrl/experiments/checkpoints.py), each node's own key in a launched run
(adrl/auth/keys.py, ``PartyKeys.own``). Nothing is unpickled before the MAC passes, so a file this run
did not write is never unpickled.

Written atomically: a temporary file, fsync, rename, fsync of the folder. Read back only whole and
verified; otherwise refused with one line naming the file and why (CheckpointRefused): unreadable, not a
checkpoint, another format version, no MAC, truncated, a MAC that does not match (tampered, another run's
key; a damaged payload also fails its SHA-256, and the line says so), another code version
(OtherCodeVersion, unless the caller allows it), another configuration or boundary. Callers then use an
older one. The code version is adrl's version and the git commit of its checkout (None when it runs from
an installed copy; uncommitted changes are not seen).

Objects that must not travel in a checkpoint (a node's oracle client, its ROS handles) are named in
``externals``: they are written as references and the loader's own objects take their place.
"""

from __future__ import annotations

import functools
import hashlib
import hmac
import io
import json
import os
import pickle
import re
import subprocess
from pathlib import Path
from typing import Any

from . import __version__
from .json_files import dumps

FORMAT = "adrl-checkpoint"
VERSION = 2
"""The format's version: 2 has the MAC line (1 had none)."""
MAC_LINE = re.compile(rb"[0-9a-f]{64}")
GIT_TIMEOUT = 2.0
"""Seconds `git rev-parse` may take, once per process, to name the commit of the source tree."""


class CheckpointRefused(Exception):
    """A checkpoint file that must not be used; the message says which and why, in one line."""


class OtherCodeVersion(CheckpointRefused):
    """A checkpoint of this run written by another version of adrl: usable only when the caller allows it."""


def config_hash(config_json: str) -> str:
    return hashlib.sha256(config_json.encode()).hexdigest()[:16]


@functools.cache
def source_commit() -> str | None:
    """The git commit of the checkout this adrl is imported from; None when it is not one (an installed copy,
    no git). Asked once per process: a checkpoint names the code that wrote it."""
    package = Path(__file__).resolve().parent
    quiet = {k: v for k, v in os.environ.items() if not k.startswith("GIT_")}  # this checkout, not a caller's
    try:
        done = subprocess.run(["git", "-C", str(package), "rev-parse", "--show-toplevel", "HEAD"], env=quiet,
                              capture_output=True, text=True, timeout=GIT_TIMEOUT, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    lines = done.stdout.split()
    if done.returncode != 0 or len(lines) != 2 or Path(lines[0]).resolve() / "src" / "adrl" != package:
        return None  # not adrl's own checkout (say, a virtual environment inside another repository)
    return lines[1]


def code_version() -> dict[str, str | None]:
    """What a checkpoint records of the code that wrote it: adrl's version and the commit of its checkout."""
    return {"adrl": __version__, "commit": source_commit()}


def describe_code(code: Any) -> str:
    """``adrl 0.1.0 (commit abc1234)``, or ``(no git commit)`` for an installed copy."""
    code = code if isinstance(code, dict) else {}
    commit = code.get("commit")
    return f"adrl {code.get('adrl')} " + (f"(commit {str(commit)[:7]})" if commit else "(no git commit)")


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


def _mac(key: bytes, line: bytes, data: bytes) -> bytes:
    return hmac.new(key, line + b"\n" + data, hashlib.sha256).hexdigest().encode()


def write_checkpoint(path: Path, fields: dict[str, Any], payload: Any, key: bytes,
                     externals: dict[str, Any] | None = None) -> int:
    """Write ``payload`` with a header of ``fields`` (plus format, version, code version, length and checksum)
    and the MAC of both with ``key``; the payload's size in bytes."""
    buffer = io.BytesIO()
    _Pickler(buffer, externals or {}).dump(payload)
    data = buffer.getvalue()
    line = dumps({**fields, "format": FORMAT, "version": VERSION, "code": code_version(), "bytes": len(data),
                  "sha256": hashlib.sha256(data).hexdigest()}, sort_keys=True).encode()
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(path.name + ".tmp")
    with open(temporary, "wb") as handle:
        handle.write(line + b"\n" + _mac(key, line, data) + b"\n" + data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(temporary, path)
    directory = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(directory)
    finally:
        os.close(directory)
    return len(data)


def read_checkpoint(path: Path, expect: dict[str, Any], key: bytes, externals: dict[str, Any] | None = None,
                    unpickle: bool = True, allow_other_version: bool = False) -> tuple[dict[str, Any], Any]:
    """The header and payload of ``path``, whose MAC with ``key`` must match and whose header must hold
    ``expect`` (the configuration's hash, what it is of) and this code version (unless
    ``allow_other_version``); CheckpointRefused naming the file and the reason otherwise. Nothing is
    unpickled before the MAC passes. Without ``unpickle`` the payload is verified but not loaded (None)."""
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise CheckpointRefused(f"checkpoint {path} refused: unreadable ({err.strerror})") from None
    line, _, rest = raw.partition(b"\n")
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
    mac, newline, data = rest[:64], rest[64:65], rest[65:]
    if not (MAC_LINE.fullmatch(mac) and newline == b"\n"):
        raise CheckpointRefused(f"checkpoint {path} refused: it has no MAC (its second line is not 64 hex digits)")
    if len(data) != header.get("bytes"):
        raise CheckpointRefused(f"checkpoint {path} refused: truncated ({len(data)} of {header.get('bytes')} "
                                f"payload bytes)")
    if not hmac.compare_digest(mac, _mac(key, line, data)):
        damaged = hashlib.sha256(data).hexdigest() != header.get("sha256")
        raise CheckpointRefused(f"checkpoint {path} refused: its MAC does not match: tampered, or written with "
                                f"another run's key" + ("; corrupt too (its payload does not match its SHA-256)"
                                                        if damaged else ""))
    if header.get("code") != code_version() and not allow_other_version:
        raise OtherCodeVersion(f"checkpoint {path} refused: written by {describe_code(header.get('code'))}, this is "
                               f"{describe_code(code_version())}; --allow-other-version goes on from it")
    for name, value in expect.items():
        if header.get(name) != value:
            what = "written for another configuration" if name == "config" else f"its {name} is {header.get(name)!r}"
            raise CheckpointRefused(f"checkpoint {path} refused: {what}, expected {value!r}")
    if not unpickle:
        return header, None
    try:
        payload = _Unpickler(io.BytesIO(data), externals or {}).load()
    except Exception as err:  # a payload of this run that does not unpickle here: another adrl's classes
        raise CheckpointRefused(f"checkpoint {path} refused: unreadable payload ({type(err).__name__})") from None
    return header, payload
