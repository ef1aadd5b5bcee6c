"""The compiled learners: JAL, JAL-AD (and so the paper's variants) and independent Sarsa, step by step.

One implementation serves both runtimes: the in-process team kernel (adrl/kernels/team_run.py)
calls these functions for every agent inside one compiled loop, and an agent node calls the same
functions once per message through ``CompiledLearner`` (adrl/kernels/agent.py). They are
``JointActionLearner`` and ``IndependentSarsa`` (the readable references) written over arrays, statement
for statement, with the same roundings and the same draws from each agent's random stream; tests compare
every episode's metrics of the two byte for byte. The arrays, sets and tables: adrl/kernels/tables.py; the
action choice: adrl/kernels/choice.py.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .base import inline
from .choice import choose
from .discovery import potential_test, rate_of, window_value
from .tables import (
    ALPHA,
    DELTA,
    GAMMA,
    INDEPENDENT,
    cell_of,
    comp_index,
    ensure,
    grow,
    has_joint,
    widen_sets,
    widen_trajectory,
)
from .world import c, combine, displacement, intended_end, potential, taken_duration

# --- the step protocol: JointActionLearner ---------------------------------------------------------


@inline
def q_at(ls: Any, li: Any, s: Any, joint: Any) -> Any:
    return ls.q[li * ls.made.shape[1] + s][cell_of(ls, li, s, joint)]


@inline
def update(ls: Any, li: Any, s: Any, joint: Any, target: Any) -> Any:
    table = ls.q[li * ls.made.shape[1] + s]
    cell = cell_of(ls, li, s, joint)
    table[cell] = table[cell] + ls.rates[li, ALPHA] * (target - table[cell])


@inline
def take(world: Any, ls: Any, li: Any, s: Any, reward: Any, relay_s: Any, relay_j: Any, n_relay: Any) -> Any:
    """JointActionLearner._take: apply the relayed discoveries, then record the state and its reward."""
    for r in range(n_relay):
        apply(world, ls, li, relay_s[r], relay_j[r])
    if ls.t_len[li, 0] + 1 >= ls.t_states.shape[1]:
        widen_trajectory(ls)
    if ls.t_len[li, 0] > 0:
        ls.t_rewards[li, ls.t_len[li, 2]] = reward
        ls.t_len[li, 2] += 1
    ls.t_states[li, ls.t_len[li, 0]] = s
    ls.t_len[li, 0] += 1
    if s != world.goal:
        ensure(world, ls, li, s)


@inline
def test_window(world: Any, ls: Any, li: Any, offset: Any) -> Any:
    """JointActionLearner._test_window (Algorithm 1, lines 16-18); a discovery goes to the found buffer."""
    end = ls.t_len[li, 0] - 1 - offset
    if end < 2 or ls.mode[li] == 0:
        return
    s1, s2, s3 = ls.t_states[li, end - 2], ls.t_states[li, end - 1], ls.t_states[li, end]
    if ls.flags[li, 2]:  # window_states 'intended'
        dx, dy = displacement(world, ls.t_joints[li, end - 2])
        s2 = intended_end(world, s1, dx, dy)
        dx, dy = displacement(world, ls.t_joints[li, end - 1])
        s3 = intended_end(world, s2, dx, dy)
    if s3 == s1:
        return
    c13 = c(world, s1, s3)
    if not math.isfinite(c13):
        return
    stride = world.stride
    joint = np.empty((world.num_agents, 2), np.int64)
    if not combine(world, ls.t_joints[li, end - 2], ls.t_joints[li, end - 1], s3 // stride - s1 // stride,
                   s3 % stride - s1 % stride, joint) or has_joint(ls, li, s1, joint):
        return
    gamma = ls.rates[li, GAMMA]
    rho_13, rho_12 = 1.0, 1.0
    if ls.flags[li, 3]:  # success_weighted
        rho_13 = success(world, ls, li, s3 // stride - s1 // stride, s3 % stride - s1 % stride)
        dx, dy = displacement(world, ls.t_joints[li, end - 2])
        rho_12 = success(world, ls, li, dx, dy)
    if ls.mode[li] == 2 and not potential_test(gamma, ls.rates[li, DELTA], c13, potential(world, s3),
                                               c(world, s1, s2), potential(world, s2), rho_13, rho_12):
        return
    q_3 = 0.0
    reached_3 = ls.t_states[li, end]  # the value as observed
    if end < ls.t_len[li, 1] and reached_3 != world.goal:
        q_3 = q_at(ls, li, reached_3, ls.t_joints[li, end])
    value = window_value(ls.t_rewards[li, end - 2], ls.t_rewards[li, end - 1], gamma, c13, q_3)
    grow(world, ls, li, s1, joint, True, value)
    n = ls.n_found[li]
    ls.found_s[li, n] = s1
    ls.found_j[li, n] = joint
    ls.n_found[li] = n + 1


@inline
def learn(world: Any, ls: Any, li: Any, joint: Any) -> Any:
    """Learner.learn: back up the previous step with Q(s, joint), then test the window. Discoveries are
    added to the found buffer, which the caller empties before each answer (``finish`` adds to it too)."""
    if ls.kind[li] == INDEPENDENT:
        independent_learn(world, ls, li, joint)
        return
    state = ls.t_states[li, ls.t_len[li, 0] - 1]
    if not has_joint(ls, li, state, joint):
        grow(world, ls, li, state, joint, False, 0.0)
    nj = ls.t_len[li, 1]
    ls.t_joints[li, nj] = joint
    ls.t_len[li, 1] = nj + 1
    for j in range(joint.shape[0]):
        if j != ls.agent[li]:
            ls.counts[li, state, j, comp_index(ls, li, state, j, joint[j, 0], joint[j, 1])] += 1.0
    if nj + 1 >= 2:
        prev_state = ls.t_states[li, ls.t_len[li, 0] - 2]
        dx, dy = displacement(world, ls.t_joints[li, nj - 1])
        count(world, ls, li, prev_state, dx, dy, state)
        target = ls.t_rewards[li, ls.t_len[li, 2] - 1] + ls.rates[li, GAMMA] ** taken_duration(
            world, prev_state, state, dx, dy) * q_at(ls, li, state, joint)
        update(ls, li, prev_state, ls.t_joints[li, nj - 1], target)
    test_window(world, ls, li, 1)


@inline
def count(world: Any, ls: Any, li: Any, start: Any, dx: Any, dy: Any, reached: Any) -> Any:
    """JointActionLearner._count: one decision's outcome, for the success-weighted potential test."""
    if not ls.flags[li, 3] or abs(dx) > world.width or abs(dy) > world.height:
        return
    k = (dx + world.width) * (2 * world.height + 1) + dy + world.height
    ls.succ[li, k, 0] += 1.0
    if reached == intended_end(world, start, dx, dy):
        ls.succ[li, k, 1] += 1.0


@inline
def success(world: Any, ls: Any, li: Any, dx: Any, dy: Any) -> Any:
    """JointActionLearner._success: the displacement's observed success rate (1 untried)."""
    if abs(dx) > world.width or abs(dy) > world.height:
        return 1.0
    k = (dx + world.width) * (2 * world.height + 1) + dy + world.height
    if ls.succ[li, k, 0] == 0.0:
        return 1.0
    return rate_of(ls.succ[li, k, 0], ls.succ[li, k, 1])


@inline
def act(world: Any, ls: Any, li: Any, s: Any, reward: Any, relay_s: Any, relay_j: Any, n_relay: Any) -> Any:
    """Learner.act: the index of the chosen component in the learner's own set at s."""
    if ls.kind[li] == INDEPENDENT:
        independent_observe(world, ls, li, s, reward, relay_s, relay_j, n_relay)
    else:
        take(world, ls, li, s, reward, relay_s, relay_j, n_relay)
    return choose(world, ls, li, s)


@inline
def finish(world: Any, ls: Any, li: Any, s: Any, reward: Any, terminal: Any, relay_s: Any, relay_j: Any,
           n_relay: Any) -> Any:
    """Learner.finish: the terminal update (none on truncation) and the last window tests."""
    if ls.kind[li] == INDEPENDENT:
        independent_observe(world, ls, li, s, reward, relay_s, relay_j, n_relay)
        if terminal and ls.ind[li, 0]:
            independent_update(ls, li, ls.ind[li, 1], ls.ind[li, 2], ls.ind_f[li, 1])
        ls.ind[li, 0] = 0
        return
    take(world, ls, li, s, reward, relay_s, relay_j, n_relay)
    if ls.t_len[li, 1] > 0:
        dx, dy = displacement(world, ls.t_joints[li, ls.t_len[li, 1] - 1])
        count(world, ls, li, ls.t_states[li, ls.t_len[li, 0] - 2], dx, dy, s)
    if terminal and ls.t_len[li, 1] > 0:
        update(ls, li, ls.t_states[li, ls.t_len[li, 0] - 2], ls.t_joints[li, ls.t_len[li, 1] - 1],
               ls.t_rewards[li, ls.t_len[li, 2] - 1])
        test_window(world, ls, li, 1)
        if ls.flags[li, 1]:
            test_window(world, ls, li, 0)
    ls.t_len[li] = 0


@inline
def apply(world: Any, ls: Any, li: Any, s: Any, joint: Any) -> Any:
    """Learner.apply: add a relayed discovery to the learner's tables (a no-op when already known)."""
    if ls.kind[li] != INDEPENDENT:
        grow(world, ls, li, s, joint, False, 0.0)
        return
    agent = ls.agent[li]
    if comp_index(ls, li, s, agent, joint[agent, 0], joint[agent, 1]) >= 0:
        return
    k = ls.n_comp[li, s, agent]
    if k == ls.comps.shape[3]:
        widen_sets(ls)
    ls.comps[li, s, agent, k, 0], ls.comps[li, s, agent, k, 1] = joint[agent, 0], joint[agent, 1]
    ls.n_comp[li, s, agent] = k + 1
    ensure(world, ls, li, s)
    ls.q[li * ls.made.shape[1] + s][k] = potential(world, s)


# --- the step protocol: IndependentSarsa -----------------------------------------------------------


@inline
def independent_observe(world: Any, ls: Any, li: Any, s: Any, reward: Any, relay_s: Any, relay_j: Any, n_relay: Any) -> Any:
    for r in range(n_relay):
        apply(world, ls, li, relay_s[r], relay_j[r])
    ls.ind_f[li, 1] = reward
    ls.ind[li, 3] = s


@inline
def independent_update(ls: Any, li: Any, s: Any, k: Any, target: Any) -> Any:
    table = ls.q[li * ls.made.shape[1] + s]
    table[k] = table[k] + ls.rates[li, ALPHA] * (target - table[k])


@inline
def independent_learn(world: Any, ls: Any, li: Any, joint: Any) -> Any:
    agent, state = ls.agent[li], ls.ind[li, 3]
    k = comp_index(ls, li, state, agent, joint[agent, 0], joint[agent, 1])
    ensure(world, ls, li, state)
    if ls.ind[li, 0]:
        discount = ls.rates[li, GAMMA] ** taken_duration(world, ls.ind[li, 1], state, ls.ind[li, 4], ls.ind[li, 5])
        target = ls.ind_f[li, 1] + discount * ls.q[li * ls.made.shape[1] + state][k]
        independent_update(ls, li, ls.ind[li, 1], ls.ind[li, 2], target)
    dx, dy = displacement(world, joint)
    ls.ind[li, 0], ls.ind[li, 1], ls.ind[li, 2], ls.ind[li, 4], ls.ind[li, 5] = 1, state, k, dx, dy
