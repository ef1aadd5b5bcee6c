"""One key file per party of a run: each node holds its own keys and no other party's.

A run's parties are the environment (``env``), the cost oracle (``oracle``) and each agent
(``agent:ID``), named as ``adrl launch --only`` names their nodes. ``make_keys`` draws a fresh
master secret, derives from it one 32-byte key per pair of parties that talk to each other
(env-agent, oracle-agent, env-oracle) and one key of each party's own (its checkpoints' MAC), writes
each party the keys it takes part in, and forgets the master. So an agent holds the keys it shares
with the environment and the oracle, and nothing that lets it tag as another agent, or as the
environment or oracle to another agent (docs/design.md, "Keys per party"). Files are JSON, mode 0600,
in a folder of mode 0700; a file that is open to others, malformed, or another party's is refused
in one line naming the file.
"""

from __future__ import annotations

import contextlib
import hashlib
import hmac
import json
import os
import secrets
import stat
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import AdrlError

ENV = "env"
ORACLE = "oracle"
KEY_LENGTH = 32
FORMAT = "adrl party keys 1"
"""The first field of every key file, so that a file of something else is refused by name."""


class AuthError(AdrlError):
    """A key file that cannot be used (missing, readable by others, malformed, another party's)."""


def agent_party(agent_id: str) -> str:
    return f"agent:{agent_id}"


def parties(agent_ids: Sequence[str]) -> tuple[str, ...]:
    """Every party of a run with these agents, in launch order."""
    return (ORACLE, ENV, *(agent_party(a) for a in agent_ids))


def key_file_name(party: str) -> str:
    """``env.key``, ``oracle.key``, ``agent-ID.key``."""
    return party.replace(":", "-") + ".key"


def _talks_with(party: str, other: str) -> bool:
    """Which pairs share a key: every agent with the environment and the oracle; the environment with the
    oracle (the run's end). Agents never share one with each other."""
    return party != other and not (party.startswith("agent:") and other.startswith("agent:"))


@dataclass(frozen=True)
class PartyKeys:
    """One party's keys: ``peers`` maps each party it talks with to the key they share; ``own`` is its own
    (the MAC of its checkpoints); ``key_set`` names the set the file belongs to (one per ``make_keys``)."""

    party: str
    key_set: str
    own: bytes
    peers: Mapping[str, bytes]

    def with_peer(self, peer: str) -> bytes:
        key = self.peers.get(peer)
        if key is None:
            raise AuthError(f"the keys of {self.party} share none with {peer}; it shares keys with "
                            f"{sorted(self.peers)}")
        return key


def make_keys(folder: Path, agent_ids: Sequence[str]) -> dict[str, Path]:
    """Fresh key files for a run with these agents in ``folder`` (made 0700), one per party, each 0600;
    the party -> file map. Refused when the folder already holds a key file (keys are never overwritten)."""
    folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    files = {party: folder / key_file_name(party) for party in parties(agent_ids)}
    existing = sorted(p.name for p in folder.glob("*.key"))
    if existing:
        raise AuthError(f"{folder} already holds key files ({', '.join(existing)}); keys are never overwritten: "
                        f"remove them or pick another folder")
    master, key_set = secrets.token_bytes(KEY_LENGTH), secrets.token_hex(8)

    def derive(label: str, *names: str) -> bytes:
        return hmac.new(master, "\0".join((label, *names)).encode(), hashlib.sha256).digest()

    for party, path in files.items():
        peers = {other: derive("adrl pair key", *sorted((party, other)))
                 for other in files if _talks_with(party, other)}
        content = {"format": FORMAT, "party": party, "key_set": key_set, "own": derive("adrl own key", party).hex(),
                   "peers": {other: key.hex() for other, key in sorted(peers.items())}}
        _write_private(path, json.dumps(content, indent=1, sort_keys=True) + "\n")
    return files


def existing_keys(folder: Path, agent_ids: Sequence[str]) -> dict[str, Path] | None:
    """The party -> file map of a run folder's keys when every party's file is there (a resumed launch goes on
    with them), None when there are none yet; AuthError when only some are."""
    files = {party: folder / key_file_name(party) for party in parties(agent_ids)}
    present = [p for p in files.values() if p.exists()]
    if not present:
        return None
    if len(present) != len(files):
        missing = sorted(p.name for p in files.values() if not p.exists())
        raise AuthError(f"{folder} holds only some of the run's key files (missing {', '.join(missing)})")
    return files


def read_keys(path: str | Path, party: str | None = None) -> PartyKeys:
    """The keys in ``path``, which must be ``party``'s (None: any party's); AuthError in one line naming the
    file otherwise."""
    path = Path(path)
    try:
        mode, text = _read_private(path)
    except OSError as err:
        raise AuthError(f"cannot read the key file {path} ({err.strerror}); expected a file made by "
                        f"`adrl keys DIR --agents ID...` or by `adrl launch` in the run folder") from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise AuthError(f"the key file {path} is open to others (mode {stat.S_IMODE(mode):o}); accepted is 600: "
                        f"chmod 600 {path}")
    try:
        data = json.loads(text)
        keys = PartyKeys(str(data["party"]), str(data["key_set"]), _key(data["own"]),
                         {str(p): _key(k) for p, k in data["peers"].items()})
        if data["format"] != FORMAT:
            raise ValueError
    except (ValueError, KeyError, TypeError, AttributeError):
        raise AuthError(f"the key file {path} is not an adrl key file; make one with `adrl keys DIR --agents ID...`"
                        ) from None
    if party is not None and keys.party != party:
        raise AuthError(f"the key file {path} is {keys.party}'s, not {party}'s: each node takes its own party's "
                        f"file ({key_file_name(party)})")
    return keys


def _write_private(path: Path, text: str) -> None:
    """A new file readable by its owner only, never through a link; FileExistsError if anything is there."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o600)
    with os.fdopen(fd, "w") as handle:
        handle.write(text)


def _read_private(path: Path) -> tuple[int, str]:
    """(mode, text) of a file read without following a link (OSError otherwise): the mode is the opened file's."""
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    with os.fdopen(fd) as handle:
        return os.fstat(handle.fileno()).st_mode, handle.read()


def _key(text: object) -> bytes:
    key = bytes.fromhex(str(text))
    if len(key) != KEY_LENGTH:
        raise ValueError
    return key


def folder_key(path: Path) -> bytes:
    """The key of an in-process run folder (its checkpoints' MAC): read from ``path``, made there (0600) the
    first time. Another run's folder has another key, so its checkpoints are refused here."""
    with contextlib.suppress(FileExistsError):  # made by the folder's first run: read it
        _write_private(path, secrets.token_hex(KEY_LENGTH) + "\n")
    try:
        mode, text = _read_private(path)
        key = bytes.fromhex(text.strip())
    except (OSError, ValueError):
        raise AuthError(f"the run's key {path} is not readable 64 hex digits; remove it to start the run afresh"
                        ) from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO) or len(key) != KEY_LENGTH:
        raise AuthError(f"the run's key {path} is open to others or not 64 hex digits (accepted: mode 600, "
                        f"{KEY_LENGTH} bytes)")
    return key
