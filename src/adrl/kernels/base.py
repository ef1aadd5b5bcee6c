"""What every compiled kernel shares: numba's jit settings, the StructRef base, the random stream and the
metric columns.

Each function here is the compiled twin of a readable one (RandomStream of adrl/rng.py, the greedy
schedule of adrl/worlds/greedy.py, EpisodeMetrics' row), written to round and draw exactly as its twin
does, so a kernel's numbers equal the reference learner's bit for bit (docs/design.md, "Compiled kernels").
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numba.core import types

from ..worlds import greedy as worlds_greedy
from ..worlds.environment import METRIC_FIELDS
from .memory import resident_only_where_written

resident_only_where_written()  # the tables' rows resident where written, not 2 MB each (kernels/memory.py)

# module-level kernels, cached on disk: compiled once per machine, loaded by every process
njit = numba.njit(cache=True, nogil=True)
inline = numba.njit(cache=True, nogil=True, inline="always")
"""For the small steps of a hot loop: inlined where called, as a call costs a reference count per array
of a bundle passed to it (a Learners bundle holds 27)."""
callback = numba.njit(cache=True)
"""For the call back into Python (object mode holds the GIL, so no nogil)."""

EPISODE, PATH_LENGTH, DECISIONS, SAMPLE_COMPLEXITY, NEW_ACTIONS, EPISODE_RETURN, STEPS, TRUNCATED, GREEDY_LENGTH, \
    GREEDY_REACHED, GREEDY_SUCCESS = (METRIC_FIELDS.index(name) for name in (
        "episode", "path_length", "decisions", "sample_complexity", "new_actions", "episode_return", "steps",
        "truncated", "greedy_path_length", "greedy_reached", "greedy_success"))
"""The kernels' metric columns, named after EpisodeMetrics' fields (compile-time constants to numba)."""


@njit
def uniform(gen: Any, block: Any, pos: Any) -> Any:
    if pos[0] == block.shape[0]:
        block[:] = gen.random(block.shape[0])
        pos[0] = 0
    value = block[pos[0]]
    pos[0] += 1
    return value


@njit
def index(gen: Any, block: Any, pos: Any, n: Any) -> Any:
    return min(int(uniform(gen, block, pos) * n), n - 1)


PCG64_MULTIPLIER = (np.uint64(0x2360ED051FC65DA4), np.uint64(0x4385DF649FCCF645))
_LOW32, _SHIFT32 = np.uint64(0xFFFFFFFF), np.uint64(32)


def pcg64_state(generator: np.random.Generator, unread: int = 0) -> np.ndarray:
    """numpy's PCG64 state as four uint64 (state high, low, increment high, low), ``unread`` draws back
    (a RandomStream's block drawn ahead but not used yet: PCG64 can step backwards)."""
    bits = np.random.PCG64()
    bits.state = generator.bit_generator.state  # type: ignore[assignment]  # a PCG64's state, as numpy gives it
    if unread:
        bits.advance(-unread)
    state, inc = bits.state["state"]["state"], bits.state["state"]["inc"]
    mask = (1 << 64) - 1
    return np.array([state >> 64, state & mask, inc >> 64, inc & mask], np.uint64)


@inline
def _mul_high(a: Any, b: Any) -> Any:
    """The high 64 bits of the 128-bit product of two uint64."""
    a_lo, a_hi, b_lo, b_hi = a & _LOW32, a >> _SHIFT32, b & _LOW32, b >> _SHIFT32
    p1, p2 = a_lo * b_hi, a_hi * b_lo
    mid = ((a_lo * b_lo) >> _SHIFT32) + (p1 & _LOW32) + (p2 & _LOW32)
    return a_hi * b_hi + (p1 >> _SHIFT32) + (p2 >> _SHIFT32) + (mid >> _SHIFT32)


@inline
def pcg64_double(rng: Any) -> Any:
    """Generator.random() of numpy's PCG64 (XSL-RR 128/64) on the state in ``rng``: the same doubles."""
    hi, lo, inc_hi, inc_lo = rng[0], rng[1], rng[2], rng[3]
    m_hi, m_lo = PCG64_MULTIPLIER
    new_lo = lo * m_lo + inc_lo
    carry = np.uint64(1) if new_lo < inc_lo else np.uint64(0)
    new_hi = _mul_high(lo, m_lo) + lo * m_hi + hi * m_lo + inc_hi + carry
    rng[0], rng[1] = new_hi, new_lo
    rot = new_hi >> np.uint64(58)
    x = new_hi ^ new_lo
    out = (x >> rot) | (x << ((np.uint64(64) - rot) & np.uint64(63)))
    return np.float64(out >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@inline
def write_metrics(out: Any, row: Any, episode: Any, path: Any, decisions: Any, complexity: Any, new_actions: Any,
                  episode_return: Any, steps: Any, truncated: Any, greedy_length: Any, greedy_reached: Any,
                  greedy_success: Any) -> Any:
    """One episode's row of EpisodeMetrics, in METRIC_FIELDS order."""
    out[row, EPISODE] = episode
    out[row, PATH_LENGTH] = path
    out[row, DECISIONS] = decisions
    out[row, SAMPLE_COMPLEXITY] = complexity
    out[row, NEW_ACTIONS] = new_actions
    out[row, EPISODE_RETURN] = episode_return
    out[row, STEPS] = steps
    out[row, TRUNCATED] = 1.0 if truncated else 0.0
    out[row, GREEDY_LENGTH] = greedy_length
    out[row, GREEDY_REACHED] = greedy_reached
    out[row, GREEDY_SUCCESS] = greedy_success


@inline
def evaluation_summary(sums: Any, n: Any) -> Any:
    """Evaluation.summary (adrl/worlds/greedy.py) of ``n`` rollouts from their sums (every length, the lengths
    that reached the goal, how many did): (the mean length of those that reached the goal, else of all;
    REACHED when any did; the fraction that did)."""
    if sums[2] > 0:
        return sums[1] / sums[2], worlds_greedy.REACHED, sums[2] / n
    return sums[0] / n, worlds_greedy.FAILED, sums[2] / n


greedy_due = inline(worlds_greedy.greedy_due)
"""The greedy schedule compiled from its one definition (adrl/worlds/greedy.py)."""


class Struct(types.StructRef):
    """A numba StructRef: compiled code takes it by reference. (A NamedTuple is passed by value: every
    call, even inlined, counts a reference to each of its arrays, and a Learners bundle holds 27.)"""

    def preprocess_fields(self, fields: Any) -> Any:
        return tuple((name, types.unliteral(typ)) for name, typ in fields)
