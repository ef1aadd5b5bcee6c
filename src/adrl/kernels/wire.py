"""An agent's usual step in one compiled call, from the StepState's bytes to the answer's bytes.

Nearly every state an agent gets is plain: no relayed discoveries, not a rollout. For those,
``CompiledAnswer`` reads the bytes in place, makes every check the agent node's general path makes (the
layout, the expected (episode, step), the state on the map, the previous joint action well formed and
holding this agent's own last component), learns from the previous joint action (an episode's first
state has none) and acts, or at the episode's last state makes the final update, and writes the answer
into a template of its bytes, tag included (kernels/tag.py): one compiled call instead of ~100
Python operations, each costing several times its idle-machine price right after a message woke the
process (docs/design.md, "Distributed speed"). It is the fast path of the agent's side of the step
protocol (adrl/protocol/agent_side.py) and works over that side's own expectation (its ``expect`` and
``sent`` arrays), moving it on in place, so the node's Python on the usual step is the call and the
publish. A state it does not take, or one that fails a check, changes nothing and goes to the general
path, which reads it with adrl.messages and names what is wrong. The calls are the compiled learner's own
(``learners.learn``, ``learners.act``, ``learners.finish``); the general path stays the reference, and tests hold the two to
the same answers byte for byte.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..auth import TAG_LENGTH
from ..cdr_layouts import (
    CDR_HEADER,
    FRAME,
    STAMP,
    cdr_offsets,
    plain_answer_fields,
    plain_answer_struct,
    plain_state_fields,
    plain_state_struct,
    read_plain_state,
)
from ..worlds.environment import Discovery, StateObservation
from ..worlds.tasks import Task
from . import learners as cl
from .agent import CompiledLearner
from .base import njit
from .tag import hmac_sha256, key_pads

NOT_TAKEN, ANSWERED, ANSWERED_FOUND, ENDED, ENDED_FOUND, LEARNED_AT_END = range(6)
"""What ``answer_plain`` did: nothing (the general path answers); answered, or answered with discoveries found
while learning; acknowledged the episode's last state (learned and made the final update), or did so and
found discoveries in the final update; or, at the last state, learned and found discoveries (then it stops
there: they are tagged with another step than the final update's, and the caller makes that update)."""

# the values of a plain StepState, in cdr_struct's order (adrl/cdr_layouts.py)
_HEADER, _SEC, _NANOSEC, _FRAME_SIZE, _FRAME, _EPISODE, _STEP, _STATE_SIZE, _X, _Y, _REWARD, _TERMINAL, \
    _TRUNCATED, _JOINT_SIZE, _JOINT = range(15)


@njit
def _u32(buf: Any, at: Any) -> Any:
    return buf[at:at + 4].view(np.uint32)[0]


@njit
def _i32(buf: Any, at: Any) -> Any:
    return buf[at:at + 4].view(np.int32)[0]


@njit
def answer_plain(world: Any, ls: Any, buf: Any, mid_at: Any, mid_size: Any, first_at: Any, first_size: Any,
                 frame: Any, expect: Any, sent: Any, extent: Any, axis_only: Any, joint: Any, no_s: Any, no_j: Any,
                 answer: Any, answer_at: Any, pads: Any, body: Any, end_answer: Any, end_body: Any,
                 state_tags: Any, tag: Any) -> Any:
    """The checks, the learning and the act (or the final update) of one plain state; NOT_TAKEN changes nothing.

    ``mid_at``/``mid_size``: the value offsets and size of a state that carries the previous joint action
    (mid-episode, or the episode's last), ``first_at``/``first_size`` those of an episode's first state (it
    carries none: nothing to learn from, only the act); ``expect``: (episode, step), moved on to the next step
    when taken (step 0: a first state); ``sent``: this agent's last component, replaced by the new one;
    ``joint``: (agents, 2) scratch; ``answer``/``answer_at``: the answer's template and the offsets of its
    stamp, episode, step and component values; ``end_answer``: the template of an answer without a component
    (the last state's acknowledgement; the same offsets up to its step); ``pads``/``body``/``end_body``: the
    key's HMAC pads and the length of each template's tagged part (0: no tag); ``state_tags``: the bytes of
    the state's tags (0: a run without keys), this agent's checked here under the same key (adrl/auth/tags.py,
    state_tag_problem) before anything else, with ``tag`` (32 bytes) as scratch."""
    agents, length = joint.shape[0], sent.shape[0]
    first = expect[1] == 0
    at, size = (first_at, first_size) if first else (mid_at, mid_size)
    values = 0 if first else agents * length
    n = len(buf)
    if n < size or n > size + 3 or (n > size and (n % 4 or buf[size:].any())):
        return NOT_TAKEN
    if buf[0] != 0 or buf[1] != 1 or _u32(buf, at[_FRAME_SIZE]) != len(frame) or _u32(buf, at[_STATE_SIZE]) != 2:
        return NOT_TAKEN
    if state_tags:  # the environment's tag for this agent, or the general path refuses it by name
        tags_from = size - state_tags
        if _u32(buf, tags_from - 4) != state_tags:
            return NOT_TAKEN
        hmac_sha256(pads, buf[:tags_from - 4], tag)
        mine = tags_from + TAG_LENGTH * ls.agent[0]
        for i in range(TAG_LENGTH):
            if buf[mine + i] != tag[i]:
                return NOT_TAKEN
    for i in range(len(frame)):
        if buf[at[_FRAME] + i] != frame[i]:
            return NOT_TAKEN
    tail = _JOINT + values
    terminal, truncated = buf[at[_TERMINAL]], buf[at[_TRUNCATED]]
    if (_u32(buf, at[_JOINT_SIZE]) != values or _u32(buf, at[tail]) != (0 if first else length)
            or _u32(buf, at[tail + 1]) != 0 or buf[at[tail + 2]] != 0 or terminal > 1 or truncated > 1):
        return NOT_TAKEN  # relays discoveries, is a rollout, or has another shape
    ended = terminal or truncated
    if first and ended:
        return NOT_TAKEN
    episode, step = _u32(buf, at[_EPISODE]), _u32(buf, at[_STEP])
    x, y = _i32(buf, at[_X]), _i32(buf, at[_Y])
    reward = buf[at[_REWARD]:at[_REWARD] + 8].view(np.float64)[0]
    if episode != expect[0] or step != expect[1] or not (0 <= x <= extent[0] and 0 <= y <= extent[1]):
        return NOT_TAKEN
    if not math.isfinite(reward):
        return NOT_TAKEN
    me = ls.agent[0]
    if not first:
        for j in range(agents):
            for c in range(length):
                joint[j, c] = _i32(buf, at[_JOINT + j * length + c])
            if length == 1:
                joint[j, 1] = 0
            elif axis_only and joint[j, 0] != 0 and joint[j, 1] != 0:
                return NOT_TAKEN
        for c in range(length):
            if joint[me, c] != sent[c]:
                return NOT_TAKEN
    ls.n_found[0] = 0
    if not first:
        cl.learn(world, ls, 0, joint)
    s = x * (extent[1] + 1) + y
    expect[1] = step + 1
    if ended:
        _stamp(end_answer, answer_at, buf, at, episode, step)
        if ls.n_found[0]:
            return LEARNED_AT_END
        cl.finish(world, ls, 0, s, reward, terminal == 1, no_s, no_j, 0)
        if end_body:
            hmac_sha256(pads, end_answer[:end_body], end_answer[end_body + 4:end_body + 4 + TAG_LENGTH])
        return ENDED_FOUND if ls.n_found[0] else ENDED
    k = cl.act(world, ls, 0, s, reward, no_s, no_j, 0)
    _stamp(answer, answer_at, buf, at, episode, step)
    for c in range(length):
        sent[c] = ls.comps[0, s, me, k, c]
        answer[answer_at[4 + c]:answer_at[4 + c] + 4].view(np.int32)[0] = sent[c]
    if body:
        hmac_sha256(pads, answer[:body], answer[body + 4:body + 4 + TAG_LENGTH])
    return ANSWERED_FOUND if ls.n_found[0] else ANSWERED


@njit
def _stamp(answer: Any, answer_at: Any, buf: Any, at: Any, episode: Any, step: Any) -> Any:
    """The answer carries the state's time and its (episode, step)."""
    answer[answer_at[0]:answer_at[0] + 4].view(np.int32)[0] = _i32(buf, at[_SEC])
    answer[answer_at[1]:answer_at[1] + 4].view(np.uint32)[0] = _u32(buf, at[_NANOSEC])
    answer[answer_at[2]:answer_at[2] + 4].view(np.uint32)[0] = episode
    answer[answer_at[3]:answer_at[3] + 4].view(np.uint32)[0] = step


class CompiledAnswer:
    """``answer_plain`` around one agent's compiled learner: the layouts, the template, the scratch, over the
    expectation of the agent's side (``expect``: the next (episode, step, greedy); ``sent``: its last
    component), which the compiled step checks and moves on itself (the side's ``FastPath``)."""

    def __init__(self, learner: CompiledLearner, agent_id: str, key: bytes | None, expect: np.ndarray,
                 sent: np.ndarray) -> None:
        task = learner.task
        self.learner = learner
        self.length = task.component_length
        tag_bytes = TAG_LENGTH if key is not None else 0
        name = agent_id.encode() + b"\x00"
        self.answer, answer_at = _template(name, self.length, tag_bytes)
        self.end_answer, end_at = _template(name, 0, tag_bytes)
        """The last state's acknowledgement: an answer without a component."""
        stamp_and_key, component = [answer_at[1], answer_at[2], answer_at[7], answer_at[8]], answer_at[10:10 + self.length]
        assert end_at[:9] == answer_at[:9], "the two templates agree up to the step"
        self.answer_at = np.array(stamp_and_key + list(component), np.int64)
        body = answer_at[11 + self.length] if key is not None else 0  # where the tag's length field starts
        end_body = end_at[11] if key is not None else 0
        pads = key_pads(key) if key is not None else np.zeros((2, 8), np.int64)
        self.expect, self.sent = expect, sent
        self.ended = False
        """Whether the last state taken was the episode's last (then ``reply`` is its acknowledgement)."""
        self._found: list[Discovery] = []
        self._before = (learner.world_struct, learner.struct)
        state_tags = TAG_LENGTH * task.num_agents if key is not None else 0
        self._after = (*_layout(task.num_agents * self.length, state_tags), *_layout(0, state_tags),
                       np.frombuffer(FRAME, np.uint8),
                       self.expect, self.sent, np.array(task.extent, np.int64),
                       _axis_only(task), np.zeros((task.num_agents, 2), np.int64), *learner.no_relay, self.answer,
                       self.answer_at, pads, body, self.end_answer, end_body, state_tags,
                       np.zeros(TAG_LENGTH, np.uint8))

    def caught_up(self) -> None:
        """The general path answers next: the learner tags later discoveries as if it had acted at the state
        last answered here (``CompiledLearner.acted_at``)."""
        self.learner.acted_at(*self.answered_at())

    def take(self, raw: bytes) -> bool:
        """Answer the state in ``raw`` if it is plain, carries this agent's tag from the environment (a run with
        keys), is the expected (episode, step) and (past step 0) holds the last component sent as this agent's:
        then ``reply`` is the plain answer's bytes, tagged when the run
        has keys, unless discoveries were found (``found``: the answer is not plain, the caller encodes
        it). At the episode's last state (``ended``) it makes the final update, as ``CompiledLearner.finish``;
        what comes next (a rollout, the next episode) is the caller's to say. False: nothing changed."""
        status = answer_plain(*self._before, np.frombuffer(raw, np.uint8), *self._after)
        if status == NOT_TAKEN:
            return False
        self._found, self.ended = [], status >= ENDED
        episode, step = self.answered_at()
        if status == ANSWERED_FOUND:  # tagged as ``learn`` tags them: with the step the learner last acted at
            self.learner.acted_at(episode, step - 1)
            self._found = self.learner.answered(episode, step)
        elif status == LEARNED_AT_END:  # learning found some: the final update as the general path makes it
            self.learner.acted_at(episode, step - 1)
            learned = self.learner.answered(episode, step - 1)
            _, _, _, state, reward, terminal, truncated, _, _, _ = read_plain_state(raw)
            self._found = learned + self.learner.finish(
                StateObservation(episode, step, state, reward, terminal, truncated, ()))  # type: ignore[arg-type]
        elif self.ended:  # the final update's discoveries are tagged with the last state's step
            self.learner.acted_at(episode, step)
            self._found = self.learner.answered(episode, step) if status == ENDED_FOUND else []
        return True

    def reply(self) -> bytes:
        """The plain answer to the last state taken (when nothing was ``found``)."""
        return (self.end_answer if self.ended else self.answer).tobytes()

    def answered_at(self) -> tuple[int, int]:
        """The (episode, step) of the last state answered (until the caller moves ``expect`` on)."""
        return int(self.expect[0]), int(self.expect[1]) - 1

    @property
    def component(self) -> tuple[int, ...]:
        """The component the last answer carries."""
        return tuple(int(v) for v in self.sent)

    def stamp_ns(self) -> int:
        """The answered state's time (the answer's header carries it)."""
        sec, nanosec = STAMP.unpack_from(self.end_answer if self.ended else self.answer,  # type: ignore[arg-type]
                                         int(self.answer_at[0]))  # an ndarray of uint8 is a buffer
        return int(sec) * 1_000_000_000 + int(nanosec)

    def found(self) -> list[Discovery]:
        """What the learner discovered from the last state answered (learning; at an episode's last state, the
        final update too)."""
        return self._found


def _template(name: bytes, length: int, tag_bytes: int) -> tuple[np.ndarray, tuple[int, ...]]:
    """A plain answer's bytes (zeros where the step writes) and its value offsets."""
    layout = plain_answer_struct(len(name), length, tag_bytes)
    template = np.frombuffer(bytearray(layout.pack(CDR_HEADER, 0, 0, len(FRAME), FRAME, len(name), name, 0, 0, length,
                                                   *([0] * length), 0, tag_bytes, *bytes(tag_bytes))), np.uint8)
    return template, cdr_offsets(plain_answer_fields(len(name), length, tag_bytes))


def _layout(joint_values: int, tag_bytes: int) -> tuple[np.ndarray, int]:
    """The value offsets and the size of a plain StepState carrying ``joint_values`` joint action values and
    ``tag_bytes`` of tags (checked before the compiled step, adrl/auth/tags.py)."""
    return (np.array(cdr_offsets(plain_state_fields(joint_values, tag_bytes)), np.int64),
            plain_state_struct(joint_values, tag_bytes).size)


def _axis_only(task: Task) -> bool:
    """Whether the task's well-formed components are those along one axis (box-pushing-n), rather than
    every component (the rule ``answer_plain`` compiles, checked here against the task's own)."""
    probes = [(0, 0), (1, 0), (0, -1), (1, 1), (-1, 1)]
    formed = [task.rules.well_formed(p[:task.component_length]) for p in probes]
    if all(formed):
        return False
    if formed == [True, True, True, False, False]:
        return True
    raise ValueError(f"task {task.kind!r}: its well-formed components are not a rule answer_plain knows")
