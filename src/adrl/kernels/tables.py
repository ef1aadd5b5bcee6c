"""The compiled learners' state (``Learners``) and their sets and tables: ActionSets and JointTable over
arrays.

A ``Learners`` bundle holds L learners of one task with N agents over S corner states: per learner and
state, each agent's component set (append-only, as ActionSets), the dense joint Q table (one flat C-order
array per state: ``q[li * S + s]``, axis j indexed by agent j's set), the counts that model the others, and
the current episode's trajectory. A component is stored as two ints (box-pushing's one-int component as
(d, 0)); a joint action as an (N, 2) array. What goes in per learner is a named ``Member``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numba import typed
from numba.core import types
from numba.experimental import structref

from ..rng import RandomStream
from ..worlds.tasks import Task
from .base import Struct, inline, njit, pcg64_state
from .world import World, displacement, duration, intended_end, potential

JAL, INDEPENDENT = 0, 1
"""Learner kinds: JointActionLearner (jal, jal-ad and the paper's variants) and IndependentSarsa."""
DISCOVERY_MODES = {"none": 0, "all": 1, "potential": 2}
"""``Member.discovery`` by LearnerConfig.discovery."""
ALPHA, GAMMA, EPSILON, DELTA = range(4)
"""Columns of ``Learners.rates``."""
MAX_AGENTS = 6
"""The largest team the kernel takes: the dense joint table holds 5**n values per state."""
FOUND = 3
"""Most discoveries one call can return (learn: one; finish: two windows)."""


@dataclass(frozen=True)
class Member:
    """What the compiled learners take of one learner: its kind and its configuration, by name (the
    learners layer makes it from a spec and a LearnerConfig: adrl/learners/compiled.py)."""

    agent: int
    kind: int
    """JAL or INDEPENDENT."""
    discovery: int
    """A value of DISCOVERY_MODES."""
    alpha: float
    gamma: float
    epsilon: float
    delta: float
    q_backup: bool
    """LearnerConfig.q_init == 'backup'."""
    test_final_window: bool
    window_intended: bool = False
    """LearnerConfig.window_states == 'intended'."""
    success_weighted: bool = False


class Learners(NamedTuple):
    """The whole state of L learners (a checkpoint is this bundle: adrl/kernels/team_run.py)."""

    agent: np.ndarray
    kind: np.ndarray
    mode: np.ndarray
    """Discovery mode per learner: 0 none, 1 all, 2 potential."""
    flags: np.ndarray
    """(L, 4) bools: q_init is 'backup'; test_final_window; window_states is 'intended'; success_weighted."""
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
    """(L, 6) independent Sarsa's memory: has a previous step, its state, its component index, current state,
    the previous joint displacement (dx, dy)."""
    ind_f: np.ndarray
    """(L, 2) independent Sarsa's memory: unused, the last reward."""
    rng: np.ndarray
    """(L, 4) uint64: each learner's PCG64 state (base.pcg64_double draws the doubles numpy would)."""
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
    succ: np.ndarray
    """(L, D, 2): per joint displacement (dx, dy) within the map's extent, index (dx + W) (2 H + 1) + dy + H,
    tries and successes (JointActionLearner.outcomes); D = 1 when no learner is success-weighted. Beyond the
    extent a move is blocked from everywhere, so it always succeeds: not counted, rate 1, as the reference's."""



@structref.register
class LearnersType(Struct):
    pass


class LearnersStruct(structref.StructRefProxy):
    pass


structref.define_proxy(LearnersStruct, LearnersType, list(Learners._fields))


@njit
def _learners_struct(fields: Any) -> Any:
    return LearnersStruct(*fields)


def learners_struct(learners: Learners) -> Any:
    """The compiled view of a Learners bundle (the same arrays)."""
    return _learners_struct(tuple(learners))


TABLE = types.float64[::1]


@njit
def _tables(flat: Any, offsets: Any) -> Any:
    tables = typed.List.empty_list(TABLE)
    for i in range(len(offsets) - 1):
        tables.append(flat[offsets[i]:offsets[i + 1]].copy())
    return tables


@njit
def _flat(tables: Any) -> Any:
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
def widen_sets(ls: Any) -> Any:
    """Twice the room for components in every set: sets outgrow any bound set in advance (pushes that
    cancel grow without end: docs/design.md, "Box pushing"). A StructRef's arrays can be replaced in place."""
    ls.comps = np.concatenate((ls.comps, np.zeros_like(ls.comps)), axis=3)
    ls.counts = np.concatenate((ls.counts, np.zeros_like(ls.counts)), axis=3)
    ls.probs = np.concatenate((ls.probs, np.zeros_like(ls.probs)), axis=2)
    ls.ev = np.concatenate((ls.ev, np.zeros_like(ls.ev)), axis=1)


@njit
def widen_trajectory(ls: Any) -> Any:
    """Twice the room for one episode's trajectory."""
    ls.t_states = np.concatenate((ls.t_states, np.zeros_like(ls.t_states)), axis=1)
    ls.t_joints = np.concatenate((ls.t_joints, np.zeros_like(ls.t_joints)), axis=1)
    ls.t_rewards = np.concatenate((ls.t_rewards, np.zeros_like(ls.t_rewards)), axis=1)


@njit
def found_of(ls: Any) -> Any:
    """The found buffers (never replaced: their shape does not depend on the room)."""
    return ls.found_s, ls.found_j, ls.n_found


@njit
def arrays_of(ls: Any) -> Any:
    """The bundle's arrays as they are now (compiled code may have replaced some: widen_sets)."""
    return (ls.agent, ls.kind, ls.mode, ls.flags, ls.rates, ls.n_comp, ls.comps, ls.made, ls.q, ls.counts,
            ls.t_states, ls.t_joints, ls.t_rewards, ls.t_len, ls.ind, ls.ind_f, ls.rng, ls.found_s,
            ls.found_j, ls.n_found, ls.probs, ls.steps, ls.others, ls.acc, ls.kk, ls.bases, ls.ev, ls.succ)


def capacity(task: Task, width: int, height: int) -> int:
    """Room for components in one agent's set at one state, to start with: A0 and every displacement the
    map allows. Sets may grow past it (pushes that cancel: docs/design.md, "Box pushing"); compiled code then
    widens the bundle (``widen_sets``)."""
    return len(task.initial_components(0)) + 2 * (width + height)


def new_learners(world: World, task: Task, members: Sequence[Member], streams: Sequence[RandomStream],
                 trajectory: int) -> Learners:
    """Learners for each member, drawing what their random streams would draw next, before any state is seen."""
    n_learners, n_agents = len(members), task.num_agents
    n_states = (world.width + 1) * world.stride
    k = capacity(task, world.width, world.height)
    n_comp = np.zeros((n_learners, n_states, n_agents), np.int64)
    comps = np.zeros((n_learners, n_states, n_agents, k, 2), np.int64)
    n_comp[...] = len(world.a0)
    comps[:, :, :, :len(world.a0)] = world.a0
    q = empty_tables(n_learners * n_states)
    return Learners(
        agent=np.array([m.agent for m in members], np.int64),
        kind=np.array([m.kind for m in members], np.int64),
        mode=np.array([m.discovery for m in members], np.int64),
        flags=np.array([(m.q_backup, m.test_final_window, m.window_intended, m.success_weighted) for m in members],
                       np.bool_).reshape(n_learners, 4),
        rates=np.array([(m.alpha, m.gamma, m.epsilon, m.delta) for m in members], np.float64),
        n_comp=n_comp, comps=comps, made=np.zeros((n_learners, n_states), np.bool_), q=q,
        counts=np.zeros((n_learners, n_states, n_agents, k)),
        t_states=np.zeros((n_learners, trajectory), np.int64),
        t_joints=np.zeros((n_learners, trajectory, n_agents, 2), np.int64),
        t_rewards=np.zeros((n_learners, trajectory)), t_len=np.zeros((n_learners, 3), np.int64),
        ind=np.zeros((n_learners, 6), np.int64), ind_f=np.zeros((n_learners, 2)),
        rng=np.array([pcg64_state(stream.generator, stream.unread) for stream in streams],
                     np.uint64).reshape(n_learners, 4),
        found_s=np.zeros((n_learners, FOUND), np.int64),
        found_j=np.zeros((n_learners, FOUND, n_agents, 2), np.int64), n_found=np.zeros(n_learners, np.int64),
        probs=np.zeros((n_learners, n_agents, k)), steps=np.zeros((n_learners, n_agents), np.int64),
        ev=np.zeros((n_learners, k)),
        others=np.array([[j for j in range(n_agents) if j != m.agent] for m in members], np.int64).reshape(
            n_learners, n_agents - 1),
        acc=np.zeros((n_learners, n_agents)), kk=np.zeros((n_learners, n_agents), np.int64),
        bases=np.zeros((n_learners, n_agents), np.int64),
        succ=np.zeros((n_learners, (2 * world.width + 1) * (2 * world.height + 1)
                       if any(m.success_weighted for m in members) else 1, 2)))


ARRAYS = tuple(name for name in Learners._fields if name != "q")


def learners_state(ls: Learners) -> dict[str, Any]:
    """A picklable copy of the learners' whole state (their tables, trajectories and random streams)."""
    return {**{name: getattr(ls, name).copy() for name in ARRAYS}, "q": tables_copy(ls.q)}


def restore_learners(state: dict[str, Any]) -> Learners:
    """Learners from ``learners_state`` (room as they had when saved)."""
    return Learners(**{name: state[name].copy() for name in ARRAYS}, q=new_tables(state["q"]))


# --- sets and tables ------------------------------------------------------------------------


@inline
def comp_index(ls: Any, li: Any, s: Any, j: Any, c0: Any, c1: Any) -> Any:
    for k in range(ls.n_comp[li, s, j]):
        if ls.comps[li, s, j, k, 0] == c0 and ls.comps[li, s, j, k, 1] == c1:
            return k
    return -1


@inline
def has_joint(ls: Any, li: Any, s: Any, joint: Any) -> Any:
    for j in range(joint.shape[0]):  # noqa: SIM110 - compiled code: a loop, not a generator
        if comp_index(ls, li, s, j, joint[j, 0], joint[j, 1]) < 0:
            return False
    return True


@inline
def cell_of(ls: Any, li: Any, s: Any, joint: Any) -> Any:
    """The flat index of a joint action in the state's table (every component is in its set)."""
    flat = 0
    for j in range(joint.shape[0]):
        flat = flat * ls.n_comp[li, s, j] + comp_index(ls, li, s, j, joint[j, 0], joint[j, 1])
    return flat


@inline
def joint_of(ls: Any, li: Any, s: Any, flat: Any, dims: Any, out: Any) -> Any:
    for j in range(dims.shape[0] - 1, -1, -1):
        k = flat % dims[j]
        flat //= dims[j]
        out[j, 0], out[j, 1] = ls.comps[li, s, j, k, 0], ls.comps[li, s, j, k, 1]


@inline
def initial_value(world: Any, ls: Any, li: Any, s: Any, joint: Any) -> Any:
    """JointActionLearner.initial_value: Q0 from Phi (docs/design.md, "Q initialisation")."""
    if not ls.flags[li, 0]:
        return potential(world, s)
    dx, dy = displacement(world, joint)
    outcome = intended_end(world, s, dx, dy)
    if outcome == world.goal:
        return 1.0
    return ls.rates[li, GAMMA] ** duration(dx, dy) * potential(world, outcome)


@inline
def ensure(world: Any, ls: Any, li: Any, s: Any) -> Any:
    """The state's table on first sight (JointActionLearner._ensure, IndependentSarsa._table)."""
    if not ls.made[li, s]:
        make_table(world, ls, li, s)


@njit
def make_table(world: Any, ls: Any, li: Any, s: Any) -> Any:
    """JAL's Q0 over A(s) and counts of 1; independent Sarsa's Phi."""
    ls.made[li, s] = True
    n_states = ls.made.shape[1]
    if ls.kind[li] == INDEPENDENT:
        table = np.empty(ls.comps.shape[3])
        table[:] = 0.0 if s == world.goal else potential(world, s)
        ls.q[li * n_states + s] = table
        return
    dims = ls.n_comp[li, s].copy()
    size = 1
    for d in dims:
        size *= d
    table = np.empty(size)
    joint = np.empty((dims.shape[0], 2), np.int64)
    for flat in range(size):
        joint_of(ls, li, s, flat, dims, joint)
        table[flat] = initial_value(world, ls, li, s, joint)
    ls.q[li * n_states + s] = table
    for j in range(dims.shape[0]):
        ls.counts[li, s, j, :dims[j]] = 1.0


@njit
def grow(world: Any, ls: Any, li: Any, s: Any, joint: Any, has_value: Any, value: Any) -> Any:
    """JointActionLearner._grow: append the joint action's components to the sets at s; new cells get Q0."""
    ensure(world, ls, li, s)
    n_agents = joint.shape[0]
    old = ls.n_comp[li, s].copy()
    grown = np.zeros(n_agents, np.bool_)
    for j in range(n_agents):
        if comp_index(ls, li, s, j, joint[j, 0], joint[j, 1]) < 0:
            k = ls.n_comp[li, s, j]
            if k == ls.comps.shape[3]:
                widen_sets(ls)
            ls.comps[li, s, j, k, 0], ls.comps[li, s, j, k, 1] = joint[j, 0], joint[j, 1]
            ls.n_comp[li, s, j] = k + 1
            grown[j] = True
    if not grown.any():
        return
    n_states = ls.made.shape[1]
    old_table = ls.q[li * n_states + s]
    dims = ls.n_comp[li, s].copy()
    size = 1
    for d in dims:
        size *= d
    table = np.empty(size)
    cell = np.empty((n_agents, 2), np.int64)
    for flat in range(size):
        rest, old_flat, inside = flat, 0, True
        stride = 1
        for j in range(n_agents - 1, -1, -1):
            k = rest % dims[j]
            rest //= dims[j]
            if k >= old[j]:
                inside = False
            old_flat += k * stride
            stride *= old[j]
        if inside:
            table[flat] = old_table[old_flat]
        else:
            joint_of(ls, li, s, flat, dims, cell)
            table[flat] = initial_value(world, ls, li, s, cell)
    ls.q[li * n_states + s] = table
    for j in range(n_agents):
        if grown[j] and j != ls.agent[li]:
            ls.counts[li, s, j, dims[j] - 1] = 1.0
    if has_value:
        table[cell_of(ls, li, s, joint)] = value


