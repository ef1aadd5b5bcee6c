"""Only the team answers: a per-run secret, a key per agent, and an HMAC-SHA256 tag on what agents send.

DDS Security (SROS2) is not available with these wheels (their Fast DDS is built
without its plugins), so adrl authenticates its own traffic (docs/agent-contract.md,
"Who may answer"). ``adrl launch`` writes a random secret to the run folder (mode
0600); hosts of a multi-host run are handed the same file. Each agent's key is
HMAC(secret, "adrl agent key\\0" + id). An answer (ActionComponent) ends with its tag
over every byte before the tag's length field, so checking it costs one HMAC over
the bytes as they arrived, whatever encoder (and padding) the agent used; a
registration's tag covers its fields. The environment, which holds the secret,
refuses a missing tag (``missing_tag``) and a wrong one (``bad_tag``) before the step
protocol sees the message, so a forger on the network can neither answer for an
agent nor make one look alive.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import stat
import struct
from collections.abc import Sequence
from pathlib import Path

from .errors import AdrlError

TAG_LENGTH = 32
_TAG_FIELD = struct.pack("<I", TAG_LENGTH)
"""The CDR length of a tag (uint8[32]), little endian, just before it at the end of a message."""


class AuthError(AdrlError):
    """A secret file that cannot be used (missing, readable by others, malformed)."""


def create_secret(path: Path) -> None:
    """A new random secret in ``path``, readable by its owner only; an existing file is kept."""
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        return
    with os.fdopen(fd, "w") as handle:
        handle.write(secrets.token_hex(32) + "\n")


def read_secret(path: str | Path) -> bytes:
    path = Path(path)
    try:
        mode = path.stat().st_mode
        text = path.read_text().strip()
    except OSError as err:
        raise AuthError(f"cannot read the run's secret {path} ({err.strerror}); expected the file `adrl launch` "
                        f"wrote to the run folder, or one made with `adrl secret FILE`") from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise AuthError(f"the run's secret {path} is open to others (mode {stat.S_IMODE(mode):o}); "
                        f"accepted is 600: chmod 600 {path}")
    try:
        secret = bytes.fromhex(text)
    except ValueError:
        secret = b""
    if len(secret) < 16:
        raise AuthError(f"the run's secret {path} is not at least 32 hex digits; make one with `adrl secret FILE`")
    return secret


def agent_key(secret: bytes, agent_id: str) -> bytes:
    return hmac.new(secret, b"adrl agent key\0" + agent_id.encode(), hashlib.sha256).digest()


def agent_keys(secret: bytes, agent_ids: Sequence[str]) -> dict[str, bytes]:
    return {agent_id: agent_key(secret, agent_id) for agent_id in agent_ids}


def sign_answer(key: bytes, raw: bytes) -> bytes:
    """``raw`` (an answer encoded with a tag of TAG_LENGTH zero bytes) with its tag in place."""
    body = raw[: -TAG_LENGTH - 4]
    return body + _TAG_FIELD + hmac.digest(key, body, "sha256")  # one-shot: no HMAC object per answer


def answer_tag_problem(key: bytes, raw: bytes) -> str | None:
    """None for a correctly tagged answer, else the reason it is refused: missing_tag or bad_tag."""
    if len(raw) < TAG_LENGTH + 8 or raw[-TAG_LENGTH - 4: -TAG_LENGTH] != _TAG_FIELD:
        return "missing_tag"
    body = raw[: -TAG_LENGTH - 4]
    if not hmac.compare_digest(hmac.digest(key, body, "sha256"), raw[-TAG_LENGTH:]):
        return "bad_tag"
    return None


def registration_tag(key: bytes, agent_id: str, learner: str, session: str, host: str) -> bytes:
    content = b"adrl register\0" + b"".join(field.encode() + b"\0" for field in (agent_id, learner, session, host))
    return hmac.new(key, content, hashlib.sha256).digest()


def registration_tag_problem(key: bytes, tag: bytes, agent_id: str, learner: str, session: str,
                             host: str) -> str | None:
    if not tag:
        return "missing_tag"
    if not hmac.compare_digest(registration_tag(key, agent_id, learner, session, host), bytes(tag)):
        return "bad_tag"
    return None
