"""The compiled learners' task rules, sets, tables and action values (over adrl/learners/team_arrays.py).

Each function is the twin of a readable one (Task's rules, ActionSets, JointTable, the learners' action
choice), written to round and draw exactly as it does (docs/design.md, "Compiled kernels").
"""

from __future__ import annotations

import math

import numpy as np

from .kernel_parts import cost as segment_cost, inline, njit, pcg64_double, phi
from .team_arrays import BOX_PUSHING, EPSILON, GAMMA, INDEPENDENT, NEAR, widen_sets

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


@inline
def box_move(world, s, joint):
    """Environment.step's move of the box: (next corner, reward, distance). Both runtimes step with it: the
    in-process team run and the environment node (adrl/learners/compiled_step.py)."""
    dx, dy = displacement(world, joint)
    if dx == 0 and dy == 0:
        return s, 0.0, 0.0
    t = moved(world, s, dx, dy)
    if t < 0:
        return s, -1.0, 0.0
    return t, 1.0 if t == world.goal else 0.0, duration(dx, dy)


# --- sets and tables ------------------------------------------------------------------------


@inline
def comp_index(ls, li, s, j, c0, c1):
    for k in range(ls.n_comp[li, s, j]):
        if ls.comps[li, s, j, k, 0] == c0 and ls.comps[li, s, j, k, 1] == c1:
            return k
    return -1


@inline
def has_joint(ls, li, s, joint):
    for j in range(joint.shape[0]):  # noqa: SIM110 - compiled code: a loop, not a generator
        if comp_index(ls, li, s, j, joint[j, 0], joint[j, 1]) < 0:
            return False
    return True


@inline
def cell_of(ls, li, s, joint):
    """The flat index of a joint action in the state's table (every component is in its set)."""
    flat = 0
    for j in range(joint.shape[0]):
        flat = flat * ls.n_comp[li, s, j] + comp_index(ls, li, s, j, joint[j, 0], joint[j, 1])
    return flat


@inline
def joint_of(ls, li, s, flat, dims, out):
    for j in range(dims.shape[0] - 1, -1, -1):
        k = flat % dims[j]
        flat //= dims[j]
        out[j, 0], out[j, 1] = ls.comps[li, s, j, k, 0], ls.comps[li, s, j, k, 1]


@inline
def initial_value(world, ls, li, s, joint):
    """JointActionLearner.initial_value: Q0 from Phi (docs/design.md, "Q initialisation")."""
    if not ls.flags[li, 0]:
        return potential(world, s)
    dx, dy = displacement(world, joint)
    outcome = s
    if dx != 0 or dy != 0:
        t = moved(world, s, dx, dy)
        if t >= 0:
            outcome = t
    if outcome == world.goal:
        return 1.0
    return ls.rates[li, GAMMA] ** duration(dx, dy) * potential(world, outcome)


@inline
def ensure(world, ls, li, s):
    """The state's table on first sight (JointActionLearner._ensure, IndependentSarsa._table)."""
    if not ls.made[li, s]:
        make_table(world, ls, li, s)


@njit
def make_table(world, ls, li, s):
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
def grow(world, ls, li, s, joint, has_value, value):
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


@inline
def expected_values(ls, li, s):
    """JointTable.expected_values into ``ls.ev[l]``: the others' axes summed out last to first, each term by
    term in component order. That is the sums nested in axis order (the last axis innermost): each
    intermediate value is made by the same operations, here one subtree at a time (no tensors)."""
    n_agents = ls.n_comp.shape[2]
    agent = ls.agent[li]
    n_own = ls.n_comp[li, s, agent]
    table = ls.q[li * ls.made.shape[1] + s]
    if n_agents == 1:
        ls.ev[li, :n_own] = table[:n_own]
        return ls.ev[li, :n_own]
    others = ls.others[li]
    dims, probs, steps = ls.n_comp[li, s], ls.probs[li], ls.steps[li]
    step = 1
    for j in range(n_agents - 1, -1, -1):
        steps[j] = step
        step *= dims[j]
        if j != agent:
            total = 0.0
            for k in range(dims[j]):
                total += ls.counts[li, s, j, k]
            for k in range(dims[j]):
                probs[j, k] = ls.counts[li, s, j, k] / total
    acc, kk, bases = ls.acc[li], ls.kk[li], ls.bases[li]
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
                ls.ev[li, a] = value
                break
    return ls.ev[li, :n_own]


@inline
def own_values(world, ls, li, s):
    """The values the learner chooses its component by, in the order of its own set."""
    ensure(world, ls, li, s)
    if ls.kind[li] == INDEPENDENT:
        return ls.q[li * ls.made.shape[1] + s][:ls.n_comp[li, s, ls.agent[li]]]
    return expected_values(ls, li, s)


@inline
def draw(ls, li):
    """RandomStream.uniform of learner l."""
    return pcg64_double(ls.rng[li])


@inline
def draw_index(ls, li, n):
    """RandomStream.index."""
    return min(int(draw(ls, li) * n), n - 1)


@inline
def choose(world, ls, li, s):
    """epsilon-greedy over own_values, ties broken at random (both references' act)."""
    n_own = ls.n_comp[li, s, ls.agent[li]]
    if draw(ls, li) < ls.rates[li, EPSILON]:
        return draw_index(ls, li, n_own)
    values = own_values(world, ls, li, s)
    best = values[0]
    for k in range(1, n_own):
        if values[k] > best:
            best = values[k]
    ties = 0
    for k in range(n_own):
        if values[k] == best:
            ties += 1
    pick = 0 if ties == 1 else draw_index(ls, li, ties)
    for k in range(n_own):
        if values[k] == best:
            if pick == 0:
                return k
            pick -= 1
    return -1


@njit
def greedy_component(world, ls, li, s):
    """The learner's greedy component at s, as its two values."""
    k = greedy(world, ls, li, s)
    return ls.comps[li, s, ls.agent[li], k, 0], ls.comps[li, s, ls.agent[li], k, 1]


@inline
def greedy(world, ls, li, s):
    """The own component index of highest value, first on ties (the learned policy)."""
    values = own_values(world, ls, li, s)
    best = 0
    for k in range(1, values.shape[0]):
        if values[k] > values[best]:
            best = k
    return best


