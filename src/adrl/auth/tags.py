"""The tags of a run's messages: HMAC-SHA256 under keys shared by two parties, bound to one run.

DDS Security (SROS2) is not available with these wheels (their Fast DDS is built without its
plugins), so adrl authenticates its own traffic (docs/agent-contract.md, "Who may answer";
docs/design.md, "Keys per party"). Each pair of parties that talk shares a key (adrl/auth/keys.py).
The environment draws a nonce when it starts; an agent learns it in the registration's first round
(the answer is tagged over the agent's fresh session, so it cannot be an old one) and registers
with a tag over it, so a registration recorded in another run is refused. From then on the two use
a session key, HMAC(pair key, nonce + session): every answer and every state of this run is tagged
with it, so nothing recorded in another run, or by another agent, is accepted.

- An answer (ActionComponent) ends with its tag over every byte before the tag's length field:
  one HMAC over the bytes as they arrived, whatever encoder (and padding) the agent used.
- A state (StepState) ends with one tag per agent, in agent order, each over every byte before the
  tags' length field under that agent's session key: one message for the team, and no agent can
  make a tag another agent accepts.
- A cost answer is tagged under the oracle-agent key over the agent's question, including a fresh
  challenge per question, and the answer.

A tag's content is unambiguous: a label, then each field with its length (``_content``).
"""

from __future__ import annotations

import hmac
import struct
from collections.abc import Sequence
from typing import Protocol

TAG_LENGTH = 32
_TAG_FIELD = struct.pack("<I", TAG_LENGTH)
"""The CDR length of a tag (uint8[32]), little endian, just before it at the end of a message."""
NONCE_LENGTH = 16


def _content(label: str, *fields: bytes | str) -> bytes:
    parts = [label.encode(), b"\0"]
    for field in fields:
        data = field.encode() if isinstance(field, str) else bytes(field)
        parts += [struct.pack("<I", len(data)), data]
    return b"".join(parts)


def _tag(key: bytes, label: str, *fields: bytes | str) -> bytes:
    return hmac.digest(key, _content(label, *fields), "sha256")


def _problem(tag: bytes, expected: bytes) -> str | None:
    if not tag:
        return "missing_tag"
    return None if hmac.compare_digest(expected, bytes(tag)) else "bad_tag"


def session_key(pair_key: bytes, nonce: bytes, session: str) -> bytes:
    """The key of one agent's messages with the environment in one run (its nonce) and one process (its
    session): what either sends under it is refused in any other run or by any other process."""
    return _tag(pair_key, "adrl session key", nonce, session)


# --- answers and states: the tag after the bytes -----------------------------------------------------------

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


def sign_state(keys: Sequence[bytes], raw: bytes) -> bytes:
    """``raw`` (a state encoded with len(keys) x TAG_LENGTH zero bytes of tags) with each agent's tag in place,
    in agent order."""
    size = TAG_LENGTH * len(keys)
    body = raw[: -size - 4]
    return body + struct.pack("<I", size) + b"".join(hmac.digest(key, body, "sha256") for key in keys)


def state_tag_problem(key: bytes, raw: bytes, index: int, agents: int) -> str | None:
    """None when the state's tag at ``index`` (of ``agents``) is ``key``'s over the bytes before the tags,
    else missing_tag or bad_tag. The tags end the message at a multiple of 4 bytes: DDS adds no padding."""
    size = TAG_LENGTH * agents
    start = len(raw) - size
    if start < 8 or raw[start - 4: start] != struct.pack("<I", size):
        return "missing_tag"
    tag = raw[start + index * TAG_LENGTH: start + (index + 1) * TAG_LENGTH]
    return None if hmac.compare_digest(hmac.digest(key, raw[: start - 4], "sha256"), tag) else "bad_tag"


# --- the registration -----------------------------------------------------------------------------------

def registration_tag(key: bytes, nonce: bytes, agent_id: str, learner: str, session: str, host: str) -> bytes:
    """An agent's registration, under the key it shares with the environment, over this run's nonce."""
    return _tag(key, "adrl register", nonce, agent_id, learner, session, host)


def registration_tag_problem(key: bytes, tag: bytes, nonce: bytes, agent_id: str, learner: str, session: str,
                             host: str) -> str | None:
    return _problem(tag, registration_tag(key, nonce, agent_id, learner, session, host))


class RegisterAnswer(Protocol):
    """A Register response (Register.srv) as rclpy gives it: the fields its tag covers, and the tag."""

    accepted: bool
    message: str
    index: int
    agent_ids: Sequence[str]
    task: str
    goal: Sequence[int]
    extent: Sequence[int]
    frame: Sequence[float]
    episodes: int
    greedy_every: int
    tag: Sequence[int]


def registered_fields(r: RegisterAnswer) -> tuple[bytes, ...]:
    """What of a Register response its tag covers, in order: every field but the nonce (covered on its own)
    and the tag, coded as docs/agent-contract.md says ("Who may answer")."""
    return (bytes([bool(r.accepted)]), r.message.encode(), struct.pack("<I", r.index), "\0".join(r.agent_ids).encode(),
            r.task.encode(), struct.pack(f"<{len(r.goal)}i", *r.goal), struct.pack(f"<{len(r.extent)}i", *r.extent),
            struct.pack(f"<{len(r.frame)}d", *r.frame), struct.pack("<I", r.episodes), struct.pack("<I", r.greedy_every))


def registered_tag(key: bytes, nonce: bytes, session: str, response: RegisterAnswer) -> bytes:
    """The environment's answer to a registration, under the pair key, over the agent's session (fresh in its
    process: an answer from another run does not carry it) and the run's nonce."""
    return _tag(key, "adrl registered", nonce, session, *registered_fields(response))


def registered_tag_problem(key: bytes, nonce: bytes, session: str, response: RegisterAnswer) -> str | None:
    return _problem(bytes(response.tag), registered_tag(key, nonce, session, response))


# --- the oracle's answers ----------------------------------------------------------------------------------

def cost_tag(key: bytes, agent_id: str, challenge: bytes, dim: int, starts: Sequence[float], ends: Sequence[float],
             costs: Sequence[float], code: str = "i") -> bytes:
    """The oracle's answer to one agent's cost question, under the key the two share, over the question
    (its fresh challenge included) and the costs; ``code``: how the states pack, "i" (int32 corners, CostBatch)
    or "d" (float64 points, PlaneCostBatch)."""
    return _tag(key, "adrl cost", agent_id, challenge, struct.pack("<I", dim),
                struct.pack(f"<{len(starts)}{code}", *starts), struct.pack(f"<{len(ends)}{code}", *ends),
                struct.pack(f"<{len(costs)}d", *costs))


def cost_tag_problem(key: bytes, tag: bytes, agent_id: str, challenge: bytes, dim: int, starts: Sequence[float],
                     ends: Sequence[float], costs: Sequence[float], code: str = "i") -> str | None:
    return _problem(tag, cost_tag(key, agent_id, challenge, dim, starts, ends, costs, code))
