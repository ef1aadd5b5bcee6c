"""The compiled learners' action values and choice: JointTable.expected_values, epsilon-greedy with random
tie-breaks, and the greedy (learned) component, drawing from each learner's stream as the references do.
"""

from __future__ import annotations

from typing import Any

from .base import inline, njit, pcg64_double
from .tables import EPSILON, INDEPENDENT, ensure


@inline
def expected_values(ls: Any, li: Any, s: Any) -> Any:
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
def own_values(world: Any, ls: Any, li: Any, s: Any) -> Any:
    """The values the learner chooses its component by, in the order of its own set."""
    ensure(world, ls, li, s)
    if ls.kind[li] == INDEPENDENT:
        return ls.q[li * ls.made.shape[1] + s][:ls.n_comp[li, s, ls.agent[li]]]
    return expected_values(ls, li, s)


@inline
def draw(ls: Any, li: Any) -> Any:
    """RandomStream.uniform of learner l."""
    return pcg64_double(ls.rng[li])


@inline
def draw_index(ls: Any, li: Any, n: Any) -> Any:
    """RandomStream.index."""
    return min(int(draw(ls, li) * n), n - 1)


@inline
def choose(world: Any, ls: Any, li: Any, s: Any) -> Any:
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
def greedy_component(world: Any, ls: Any, li: Any, s: Any) -> Any:
    """The learner's greedy component at s, as its two values."""
    k = greedy(world, ls, li, s)
    return ls.comps[li, s, ls.agent[li], k, 0], ls.comps[li, s, ls.agent[li], k, 1]


@inline
def greedy(world: Any, ls: Any, li: Any, s: Any) -> Any:
    """The own component index of highest value, first on ties (the learned policy)."""
    values = own_values(world, ls, li, s)
    best = 0
    for k in range(1, values.shape[0]):
        if values[k] > values[best]:
            best = k
    return best


