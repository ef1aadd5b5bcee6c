"""The compiled (numba) learners of box-pushing teams: JAL, JAL-AD and independent Sarsa.

One implementation serves both runtimes: the in-process team kernel (adrl/learners/fast_team_run.py)
calls these functions for every agent inside one compiled loop, and an agent node calls the same
functions once per message through ``CompiledLearner`` (adrl/learners/compiled_learner.py). They are
``JointActionLearner`` and ``IndependentSarsa`` (the readable references) written over arrays, statement
for statement, with the same roundings and the same draws from each agent's random stream; tests compare
every episode's metrics of the two byte for byte.

Arrays (a ``Learners`` bundle holds L learners of one task with N agents over S corner states):
per learner and state, each agent's component set (append-only, as ActionSets), the dense joint Q table
(one flat C-order array per state: ``q[l * S + s]``, axis j indexed by agent j's set), the counts that
model the others, and the current episode's trajectory. A component is stored as two ints (box-pushing's
one-int component as (d, 0)); a joint action as an (N, 2) array.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from numba.core import types
from numba.experimental import structref

from .kernel_parts import cost as segment_cost, inline, njit, pcg64_double, phi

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
    call, even inlined, counts a reference to each of its arrays, and a Learners bundle holds 30.)"""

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
    return (WorldStruct if isinstance(bundle, World) else LearnersStruct)(*bundle)


@njit
def widen_sets(ls):
    """Twice the room for components in every set: sets outgrow any bound set in advance (pushes that
    cancel grow without end: docs/design.md, "Box pushing"). A StructRef's arrays can be replaced in place."""
    n_l, n_s, n_a, room = ls.comps.shape[0], ls.comps.shape[1], ls.comps.shape[2], ls.comps.shape[3]
    comps = np.zeros((n_l, n_s, n_a, 2 * room, 2), np.int64)
    comps[:, :, :, :room] = ls.comps
    ls.comps = comps
    counts = np.zeros((n_l, n_s, n_a, 2 * room))
    counts[:, :, :, :room] = ls.counts
    ls.counts = counts
    probs = np.zeros((n_l, n_a, 2 * room))
    probs[:, :, :room] = ls.probs
    ls.probs = probs
    ev = np.zeros((n_l, 2 * room))
    ev[:, :room] = ls.ev
    ls.ev = ev


@njit
def widen_trajectory(ls):
    """Twice the room for one episode's trajectory."""
    n_l, length, n_a = ls.t_states.shape[0], ls.t_states.shape[1], ls.t_joints.shape[2]
    states = np.zeros((n_l, 2 * length), np.int64)
    states[:, :length] = ls.t_states
    ls.t_states = states
    joints = np.zeros((n_l, 2 * length, n_a, 2), np.int64)
    joints[:, :length] = ls.t_joints
    ls.t_joints = joints
    rewards = np.zeros((n_l, 2 * length))
    rewards[:, :length] = ls.t_rewards
    ls.t_rewards = rewards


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


# --- the task's rules --------------------------------------------------------------------------


@inline
def displacement(world, joint):
    if world.task == BOX_PUSHING:
        return joint[0, 0], joint[1, 0]
    dx, dy = 0, 0
    for j in range(joint.shape[0]):
        dx += joint[j, 0]
        dy += joint[j, 1]
    return dx, dy


@inline
def duration(dx, dy):
    return math.sqrt(dx * dx + dy * dy)


@inline
def combine(world, first, second, dx, dy, out):
    """Task.combine: the joint action s1 -> s3 into ``out``; False when the components cannot express it."""
    if world.task == BOX_PUSHING:
        out[0, 0], out[0, 1], out[1, 0], out[1, 1] = dx, 0, dy, 0
        return True
    sx, sy = 0, 0
    for j in range(first.shape[0]):
        out[j, 0] = first[j, 0] + second[j, 0]
        out[j, 1] = first[j, 1] + second[j, 1]
        if out[j, 0] != 0 and out[j, 1] != 0:
            return False
        sx += out[j, 0]
        sy += out[j, 1]
    return sx == dx and sy == dy


@inline
def c(world, a, b):
    """c(s, s'): short moves from the dense ``near`` table, the rest from the pair cache."""
    stride = world.stride
    dx, dy = b // stride - a // stride, b % stride - a % stride
    if -NEAR <= dx <= NEAR and -NEAR <= dy <= NEAR:
        value = world.near[a, dx + NEAR, dy + NEAR]
        if value != value:
            value = segment_cost(world.obst, world.width, world.height, world.cache, a, b, stride, world.oracle)
            world.near[a, dx + NEAR, dy + NEAR] = value
        return value
    return segment_cost(world.obst, world.width, world.height, world.cache, a, b, stride, world.oracle)


@inline
def potential(world, s):
    return phi(s // world.stride, s % world.stride, world.goal // world.stride, world.goal % world.stride)


@inline
def moved(world, s, dx, dy):
    """The corner s + (dx, dy) when that move is feasible, else -1."""
    x, y = s // world.stride + dx, s % world.stride + dy
    if not (0 <= x <= world.width and 0 <= y <= world.height):
        return -1
    t = x * world.stride + y
    return t if c(world, s, t) < math.inf else -1


# --- sets and tables ------------------------------------------------------------------------


@inline
def comp_index(ls, l, s, j, c0, c1):
    for k in range(ls.n_comp[l, s, j]):
        if ls.comps[l, s, j, k, 0] == c0 and ls.comps[l, s, j, k, 1] == c1:
            return k
    return -1


@inline
def has_joint(ls, l, s, joint):
    for j in range(joint.shape[0]):
        if comp_index(ls, l, s, j, joint[j, 0], joint[j, 1]) < 0:
            return False
    return True


@inline
def cell_of(ls, l, s, joint):
    """The flat index of a joint action in the state's table (every component is in its set)."""
    flat = 0
    for j in range(joint.shape[0]):
        flat = flat * ls.n_comp[l, s, j] + comp_index(ls, l, s, j, joint[j, 0], joint[j, 1])
    return flat


@inline
def joint_of(ls, l, s, flat, dims, out):
    for j in range(dims.shape[0] - 1, -1, -1):
        k = flat % dims[j]
        flat //= dims[j]
        out[j, 0], out[j, 1] = ls.comps[l, s, j, k, 0], ls.comps[l, s, j, k, 1]


@inline
def initial_value(world, ls, l, s, joint):
    """JointActionLearner.initial_value: Q0 from Phi (docs/design.md, "Q initialisation")."""
    if not ls.flags[l, 0]:
        return potential(world, s)
    dx, dy = displacement(world, joint)
    outcome = s
    if dx != 0 or dy != 0:
        t = moved(world, s, dx, dy)
        if t >= 0:
            outcome = t
    if outcome == world.goal:
        return 1.0
    return ls.rates[l, GAMMA] ** duration(dx, dy) * potential(world, outcome)


@inline
def ensure(world, ls, l, s):
    """The state's table on first sight (JointActionLearner._ensure, IndependentSarsa._table)."""
    if not ls.made[l, s]:
        make_table(world, ls, l, s)


@njit
def make_table(world, ls, l, s):
    """JAL's Q0 over A(s) and counts of 1; independent Sarsa's Phi."""
    ls.made[l, s] = True
    n_states = ls.made.shape[1]
    if ls.kind[l] == INDEPENDENT:
        table = np.empty(ls.comps.shape[3])
        table[:] = 0.0 if s == world.goal else potential(world, s)
        ls.q[l * n_states + s] = table
        return
    dims = ls.n_comp[l, s].copy()
    size = 1
    for d in dims:
        size *= d
    table = np.empty(size)
    joint = np.empty((dims.shape[0], 2), np.int64)
    for flat in range(size):
        joint_of(ls, l, s, flat, dims, joint)
        table[flat] = initial_value(world, ls, l, s, joint)
    ls.q[l * n_states + s] = table
    for j in range(dims.shape[0]):
        ls.counts[l, s, j, :dims[j]] = 1.0


@njit
def grow(world, ls, l, s, joint, has_value, value):
    """JointActionLearner._grow: append the joint action's components to the sets at s; new cells get Q0."""
    ensure(world, ls, l, s)
    n_agents = joint.shape[0]
    old = ls.n_comp[l, s].copy()
    grown = np.zeros(n_agents, np.bool_)
    for j in range(n_agents):
        if comp_index(ls, l, s, j, joint[j, 0], joint[j, 1]) < 0:
            k = ls.n_comp[l, s, j]
            if k == ls.comps.shape[3]:
                widen_sets(ls)
            ls.comps[l, s, j, k, 0], ls.comps[l, s, j, k, 1] = joint[j, 0], joint[j, 1]
            ls.n_comp[l, s, j] = k + 1
            grown[j] = True
    if not grown.any():
        return
    n_states = ls.made.shape[1]
    old_table = ls.q[l * n_states + s]
    dims = ls.n_comp[l, s].copy()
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
            joint_of(ls, l, s, flat, dims, cell)
            table[flat] = initial_value(world, ls, l, s, cell)
    ls.q[l * n_states + s] = table
    for j in range(n_agents):
        if grown[j] and j != ls.agent[l]:
            ls.counts[l, s, j, dims[j] - 1] = 1.0
    if has_value:
        table[cell_of(ls, l, s, joint)] = value


@inline
def expected_values(ls, l, s):
    """JointTable.expected_values into ``ls.ev[l]``: the others' axes summed out last to first, each term by
    term in component order. That is the sums nested in axis order (the last axis innermost): each
    intermediate value is made by the same operations, here one subtree at a time (no tensors)."""
    n_agents = ls.n_comp.shape[2]
    agent = ls.agent[l]
    n_own = ls.n_comp[l, s, agent]
    table = ls.q[l * ls.made.shape[1] + s]
    if n_agents == 1:
        ls.ev[l, :n_own] = table[:n_own]
        return ls.ev[l, :n_own]
    others = ls.others[l]
    dims, probs, steps = ls.n_comp[l, s], ls.probs[l], ls.steps[l]
    step = 1
    for j in range(n_agents - 1, -1, -1):
        steps[j] = step
        step *= dims[j]
        if j != agent:
            total = 0.0
            for k in range(dims[j]):
                total += ls.counts[l, s, j, k]
            for k in range(dims[j]):
                probs[j, k] = ls.counts[l, s, j, k] / total
    acc, kk, bases = ls.acc[l], ls.kk[l], ls.bases[l]
    deepest = n_agents - 2
    for a in range(n_own):
        level = 0
        bases[0] = a * steps[agent]
        kk[0] = 0
        while True:
            if level < deepest:  # go down to the first child
                bases[level + 1] = bases[level]
                kk[level + 1] = 0
                level += 1
                continue
            axis, base = others[level], bases[level]
            value = table[base] * probs[axis, 0]
            for k in range(1, dims[axis]):
                value = value + table[base + k * steps[axis]] * probs[axis, k]
            while level > 0:  # this subtree's value goes into its parent's sum
                level -= 1
                axis = others[level]
                term = value * probs[axis, kk[level]]
                acc[level] = term if kk[level] == 0 else acc[level] + term
                kk[level] += 1
                if kk[level] < dims[axis]:
                    bases[level + 1] = bases[level] + kk[level] * steps[axis]
                    kk[level + 1] = 0
                    level += 1
                    break
                value = acc[level]
            else:
                ls.ev[l, a] = value
                break
    return ls.ev[l, :n_own]


@inline
def own_values(world, ls, l, s):
    """The values the learner chooses its component by, in the order of its own set."""
    ensure(world, ls, l, s)
    if ls.kind[l] == INDEPENDENT:
        return ls.q[l * ls.made.shape[1] + s][:ls.n_comp[l, s, ls.agent[l]]]
    return expected_values(ls, l, s)


@inline
def draw(ls, l):
    """RandomStream.uniform of learner l."""
    return pcg64_double(ls.rng[l])


@inline
def draw_index(ls, l, n):
    """RandomStream.index."""
    return min(int(draw(ls, l) * n), n - 1)


@inline
def choose(world, ls, l, s):
    """epsilon-greedy over own_values, ties broken at random (both references' act)."""
    n_own = ls.n_comp[l, s, ls.agent[l]]
    if draw(ls, l) < ls.rates[l, EPSILON]:
        return draw_index(ls, l, n_own)
    values = own_values(world, ls, l, s)
    best = values[0]
    for k in range(1, n_own):
        if values[k] > best:
            best = values[k]
    ties = 0
    for k in range(n_own):
        if values[k] == best:
            ties += 1
    pick = 0 if ties == 1 else draw_index(ls, l, ties)
    for k in range(n_own):
        if values[k] == best:
            if pick == 0:
                return k
            pick -= 1
    return -1


@njit
def greedy_component(world, ls, l, s):
    """The learner's greedy component at s, as its two values."""
    k = greedy(world, ls, l, s)
    return ls.comps[l, s, ls.agent[l], k, 0], ls.comps[l, s, ls.agent[l], k, 1]


@inline
def greedy(world, ls, l, s):
    """The own component index of highest value, first on ties (the learned policy)."""
    values = own_values(world, ls, l, s)
    best = 0
    for k in range(1, values.shape[0]):
        if values[k] > values[best]:
            best = k
    return best


# --- the step protocol: JointActionLearner ---------------------------------------------------------


@inline
def q_at(ls, l, s, joint):
    return ls.q[l * ls.made.shape[1] + s][cell_of(ls, l, s, joint)]


@inline
def update(ls, l, s, joint, target):
    table = ls.q[l * ls.made.shape[1] + s]
    cell = cell_of(ls, l, s, joint)
    table[cell] = table[cell] + ls.rates[l, ALPHA] * (target - table[cell])


@inline
def take(world, ls, l, s, reward, relay_s, relay_j, n_relay):
    """JointActionLearner._take: apply the relayed discoveries, then record the state and its reward."""
    for r in range(n_relay):
        apply(world, ls, l, relay_s[r], relay_j[r])
    if ls.t_len[l, 0] + 1 >= ls.t_states.shape[1]:
        widen_trajectory(ls)
    if ls.t_len[l, 0] > 0:
        ls.t_rewards[l, ls.t_len[l, 2]] = reward
        ls.t_len[l, 2] += 1
    ls.t_states[l, ls.t_len[l, 0]] = s
    ls.t_len[l, 0] += 1
    if s != world.goal:
        ensure(world, ls, l, s)


@inline
def test_window(world, ls, l, offset):
    """JointActionLearner._test_window (Algorithm 1, lines 16-18); a discovery goes to the found buffer."""
    end = ls.t_len[l, 0] - 1 - offset
    if end < 2 or ls.mode[l] == 0:
        return
    s1, s2, s3 = ls.t_states[l, end - 2], ls.t_states[l, end - 1], ls.t_states[l, end]
    if s3 == s1:
        return
    c13 = c(world, s1, s3)
    if not math.isfinite(c13):
        return
    stride = world.stride
    joint = np.empty((world.num_agents, 2), np.int64)
    if not combine(world, ls.t_joints[l, end - 2], ls.t_joints[l, end - 1], s3 // stride - s1 // stride,
                   s3 % stride - s1 % stride, joint) or has_joint(ls, l, s1, joint):
        return
    gamma = ls.rates[l, GAMMA]
    if ls.mode[l] == 2:
        phi_3, phi_2 = potential(world, s3), potential(world, s2)
        lhs = math.inf if math.isinf(phi_3) else gamma ** c13 * phi_3
        rhs = math.inf if math.isinf(phi_2) else (1.0 + ls.rates[l, DELTA]) * gamma ** c(world, s1, s2) * phi_2
        if not lhs > rhs:
            return
    q_3 = 0.0
    if end < ls.t_len[l, 1] and s3 != world.goal:
        q_3 = q_at(ls, l, s3, ls.t_joints[l, end])
    value = ls.t_rewards[l, end - 2] + ls.t_rewards[l, end - 1] + gamma ** c13 * q_3
    grow(world, ls, l, s1, joint, True, value)
    n = ls.n_found[l]
    ls.found_s[l, n] = s1
    ls.found_j[l, n] = joint
    ls.n_found[l] = n + 1


@inline
def learn(world, ls, l, joint):
    """Learner.learn: back up the previous step with Q(s, joint), then test the window. Discoveries are
    added to the found buffer, which the caller empties before each answer (``finish`` adds to it too)."""
    if ls.kind[l] == INDEPENDENT:
        independent_learn(world, ls, l, joint)
        return
    state = ls.t_states[l, ls.t_len[l, 0] - 1]
    if not has_joint(ls, l, state, joint):
        grow(world, ls, l, state, joint, False, 0.0)
    nj = ls.t_len[l, 1]
    ls.t_joints[l, nj] = joint
    ls.t_len[l, 1] = nj + 1
    for j in range(joint.shape[0]):
        if j != ls.agent[l]:
            ls.counts[l, state, j, comp_index(ls, l, state, j, joint[j, 0], joint[j, 1])] += 1.0
    if nj + 1 >= 2:
        prev_state = ls.t_states[l, ls.t_len[l, 0] - 2]
        dx, dy = displacement(world, ls.t_joints[l, nj - 1])
        target = ls.t_rewards[l, ls.t_len[l, 2] - 1] + ls.rates[l, GAMMA] ** duration(dx, dy) * q_at(
            ls, l, state, joint)
        update(ls, l, prev_state, ls.t_joints[l, nj - 1], target)
    test_window(world, ls, l, 1)


@inline
def act(world, ls, l, s, reward, relay_s, relay_j, n_relay):
    """Learner.act: the index of the chosen component in the learner's own set at s."""
    if ls.kind[l] == INDEPENDENT:
        independent_observe(world, ls, l, s, reward, relay_s, relay_j, n_relay)
    else:
        take(world, ls, l, s, reward, relay_s, relay_j, n_relay)
    return choose(world, ls, l, s)


@inline
def finish(world, ls, l, s, reward, terminal, relay_s, relay_j, n_relay):
    """Learner.finish: the terminal update (none on truncation) and the last window tests."""
    if ls.kind[l] == INDEPENDENT:
        independent_observe(world, ls, l, s, reward, relay_s, relay_j, n_relay)
        if terminal and ls.ind[l, 0]:
            independent_update(ls, l, ls.ind[l, 1], ls.ind[l, 2], ls.ind_f[l, 1])
        ls.ind[l, 0] = 0
        return
    take(world, ls, l, s, reward, relay_s, relay_j, n_relay)
    if terminal and ls.t_len[l, 1] > 0:
        update(ls, l, ls.t_states[l, ls.t_len[l, 0] - 2], ls.t_joints[l, ls.t_len[l, 1] - 1],
               ls.t_rewards[l, ls.t_len[l, 2] - 1])
        test_window(world, ls, l, 1)
        if ls.flags[l, 1]:
            test_window(world, ls, l, 0)
    ls.t_len[l] = 0


@inline
def apply(world, ls, l, s, joint):
    """Learner.apply: add a relayed discovery to the learner's tables (a no-op when already known)."""
    if ls.kind[l] != INDEPENDENT:
        grow(world, ls, l, s, joint, False, 0.0)
        return
    agent = ls.agent[l]
    if comp_index(ls, l, s, agent, joint[agent, 0], joint[agent, 1]) >= 0:
        return
    k = ls.n_comp[l, s, agent]
    if k == ls.comps.shape[3]:
        widen_sets(ls)
    ls.comps[l, s, agent, k, 0], ls.comps[l, s, agent, k, 1] = joint[agent, 0], joint[agent, 1]
    ls.n_comp[l, s, agent] = k + 1
    ensure(world, ls, l, s)
    ls.q[l * ls.made.shape[1] + s][k] = potential(world, s)


# --- the step protocol: IndependentSarsa -----------------------------------------------------------


@inline
def independent_observe(world, ls, l, s, reward, relay_s, relay_j, n_relay):
    for r in range(n_relay):
        apply(world, ls, l, relay_s[r], relay_j[r])
    ls.ind_f[l, 1] = reward
    ls.ind[l, 3] = s


@inline
def independent_update(ls, l, s, k, target):
    table = ls.q[l * ls.made.shape[1] + s]
    table[k] = table[k] + ls.rates[l, ALPHA] * (target - table[k])


@inline
def independent_learn(world, ls, l, joint):
    agent, state = ls.agent[l], ls.ind[l, 3]
    k = comp_index(ls, l, state, agent, joint[agent, 0], joint[agent, 1])
    ensure(world, ls, l, state)
    if ls.ind[l, 0]:
        target = ls.ind_f[l, 1] + ls.ind_f[l, 0] * ls.q[l * ls.made.shape[1] + state][k]
        independent_update(ls, l, ls.ind[l, 1], ls.ind[l, 2], target)
    dx, dy = displacement(world, joint)
    ls.ind[l, 0], ls.ind[l, 1], ls.ind[l, 2] = 1, state, k
    ls.ind_f[l, 0] = ls.rates[l, GAMMA] ** duration(dx, dy)
