"""The arrays of the compiled box-pushing learners and the numba StructRefs that carry them.

A ``Learners`` bundle holds L learners of one task with N agents over S corner states: per learner and
state, each agent's component set (append-only, as ActionSets), the dense joint Q table (one flat C-order
array per state: ``q[li * S + s]``, axis j indexed by agent j's set), the counts that model the others, and
the current episode's trajectory. A component is stored as two ints (box-pushing's one-int component as
(d, 0)); a joint action as an (N, 2) array. ``World`` is what the learners know of the world.
The functions over them: adrl/learners/team_tables.py and fast_team.py.
"""


from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numba import typed
from numba.core import types
from numba.experimental import structref

from .kernel_parts import njit

BOX_PUSHING, BOX_PUSHING_N = 0, 1
"""Task codes: how a joint action displaces the box and how two combine (adrl/worlds/task_rules)."""
TASK_CODES = {"box-pushing": BOX_PUSHING, "box-pushing-n": BOX_PUSHING_N}
JAL, INDEPENDENT = 0, 1
"""Learner kinds: JointActionLearner (jal, jal-ad) and IndependentSarsa (independent)."""
ALPHA, GAMMA, EPSILON, DELTA = range(4)
"""Columns of ``Learners.rates``."""
MAX_AGENTS = 6
"""The largest team the kernel takes: the dense joint table holds 5**n values per state."""
NEAR = 4
"""Moves of at most NEAR along each axis have their cost in a dense table (NaN: not asked yet)."""
FOUND = 3
"""Most discoveries one call can return (learn: one; finish: two windows)."""


class World(NamedTuple):
    """What the learners know of the world: the goal, the task's rules and the cost oracle c(s, s')."""

    obst: np.ndarray
    """Obstacle tiles (rows x columns); empty when c(s, s') comes from an oracle handle."""
    width: int
    height: int
    stride: int
    """Corner (x, y) is the index x * stride + y."""
    goal: int
    task: int
    num_agents: int
    a0: np.ndarray
    """A0 of every agent, (|A0|, 2)."""
    cache: object
    """numba typed Dict: c(s, s') by corner pair."""
    near: np.ndarray
    """(S, 2 NEAR + 1, 2 NEAR + 1): c(s, s + (dx, dy)) for short moves, NaN until asked."""
    oracle: int
    """kernel_parts.COMPILED, or the handle of the cost function to call back."""


class Learners(NamedTuple):
    """The whole state of L learners (a checkpoint is this bundle: adrl/learners/fast_team_run.py)."""

    agent: np.ndarray
    kind: np.ndarray
    mode: np.ndarray
    """Discovery mode per learner: 0 none, 1 all, 2 potential."""
    flags: np.ndarray
    """(L, 2) bools: q_init is 'backup'; test_final_window."""
    rates: np.ndarray
    """(L, 4): alpha, gamma, epsilon, delta."""
    n_comp: np.ndarray
    comps: np.ndarray
    made: np.ndarray
    q: object
    """numba typed List of float64 arrays, index l * S + s."""
    counts: np.ndarray
    t_states: np.ndarray
    t_joints: np.ndarray
    t_rewards: np.ndarray
    t_len: np.ndarray
    """(L, 3): states, joints and rewards of the current episode."""
    ind: np.ndarray
    """(L, 4) independent Sarsa's memory: has a previous step, its state, its component index, current state."""
    ind_f: np.ndarray
    """(L, 2) independent Sarsa's memory: the previous step's discount, the last reward."""
    rng: np.ndarray
    """(L, 4) uint64: each learner's PCG64 state (kernel_parts.pcg64_double draws the doubles numpy would)."""
    found_s: np.ndarray
    found_j: np.ndarray
    n_found: np.ndarray
    probs: np.ndarray
    """(L, N, K) scratch: the model of each other agent at the state being valued."""
    steps: np.ndarray
    """(L, N) scratch: each axis's step in the flat table."""
    others: np.ndarray
    """(L, N - 1): the other agents' axes, in order."""
    acc: np.ndarray
    kk: np.ndarray
    bases: np.ndarray
    """(L, N) scratch of the nested sums: each level's running sum, component, and table offset."""
    ev: np.ndarray
    """(L, K) scratch: the values of the learner's own components."""


class _Struct(types.StructRef):
    """A numba StructRef: compiled code takes it by reference. (A NamedTuple is passed by value: every
    call, even inlined, counts a reference to each of its arrays, and a Learners bundle holds 27.)"""

    def preprocess_fields(self, fields: Any) -> Any:
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


@structref.register
class WorldType(_Struct):
    pass


@structref.register
class LearnersType(_Struct):
    pass


class WorldStruct(structref.StructRefProxy):
    pass


class LearnersStruct(structref.StructRefProxy):
    pass


structref.define_proxy(WorldStruct, WorldType, list(World._fields))
structref.define_proxy(LearnersStruct, LearnersType, list(Learners._fields))


def struct(bundle: World | Learners) -> Any:
    """The compiled view of a bundle (the same arrays: changes made through it show in the bundle)."""
    return (_world_struct if isinstance(bundle, World) else _learners_struct)(tuple(bundle))


# Made in compiled code, these are cached on disk like every kernel; made from Python (a StructRefProxy
# called from Python, a typed List filled from Python), numba compiles their constructors anew in every
# process: ~1 s of each agent node's start-up and of each worker's (docs/design.md, "Compiled kernels").

@njit
def _world_struct(fields):
    return WorldStruct(*fields)


@njit
def _learners_struct(fields):
    return LearnersStruct(*fields)


TABLE = types.float64[::1]


@njit
def _tables(flat, offsets):
    tables = typed.List.empty_list(TABLE)
    for i in range(len(offsets) - 1):
        tables.append(flat[offsets[i]:offsets[i + 1]].copy())
    return tables


@njit
def _flat(tables):
    offsets = np.zeros(len(tables) + 1, np.int64)
    for i in range(len(tables)):
        offsets[i + 1] = offsets[i] + len(tables[i])
    flat = np.empty(offsets[-1])
    for i in range(len(tables)):
        flat[offsets[i]:offsets[i + 1]] = tables[i]
    return flat, offsets


def new_tables(tables: Sequence[np.ndarray]) -> Any:
    """A typed List holding copies of ``tables`` (float64 vectors): the q of a Learners bundle."""
    sizes = np.fromiter((len(t) for t in tables), np.int64, len(tables))
    flat = np.concatenate(tables).astype(np.float64) if len(tables) else np.zeros(0)
    return _tables(flat, np.concatenate(([0], np.cumsum(sizes))))


def empty_tables(count: int) -> Any:
    """A typed List of ``count`` empty tables (a state's table is made when the state is first seen)."""
    return _tables(np.zeros(0), np.zeros(count + 1, np.int64))


def tables_copy(tables: Any) -> list[np.ndarray]:
    """Copies of a typed List's tables, as plain arrays (what checkpoints keep)."""
    flat, offsets = _flat(tables)
    return np.split(flat, offsets[1:-1])


@njit
def widen_sets(ls):
    """Twice the room for components in every set: sets outgrow any bound set in advance (pushes that
    cancel grow without end: docs/design.md, "Box pushing"). A StructRef's arrays can be replaced in place."""
    ls.comps = np.concatenate((ls.comps, np.zeros_like(ls.comps)), axis=3)
    ls.counts = np.concatenate((ls.counts, np.zeros_like(ls.counts)), axis=3)
    ls.probs = np.concatenate((ls.probs, np.zeros_like(ls.probs)), axis=2)
    ls.ev = np.concatenate((ls.ev, np.zeros_like(ls.ev)), axis=1)


@njit
def widen_trajectory(ls):
    """Twice the room for one episode's trajectory."""
    ls.t_states = np.concatenate((ls.t_states, np.zeros_like(ls.t_states)), axis=1)
    ls.t_joints = np.concatenate((ls.t_joints, np.zeros_like(ls.t_joints)), axis=1)
    ls.t_rewards = np.concatenate((ls.t_rewards, np.zeros_like(ls.t_rewards)), axis=1)


@njit
def found_of(ls):
    """The found buffers (never replaced: their shape does not depend on the room)."""
    return ls.found_s, ls.found_j, ls.n_found


@njit
def arrays_of(ls):
    """The bundle's arrays as they are now (compiled code may have replaced some: widen_sets)."""
    return (ls.agent, ls.kind, ls.mode, ls.flags, ls.rates, ls.n_comp, ls.comps, ls.made, ls.q, ls.counts,
            ls.t_states, ls.t_joints, ls.t_rewards, ls.t_len, ls.ind, ls.ind_f, ls.rng, ls.found_s,
            ls.found_j, ls.n_found, ls.probs, ls.steps, ls.others, ls.acc, ls.kk, ls.bases, ls.ev)


