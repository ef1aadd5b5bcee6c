"""Bare numba loops, the limit the compiled kernels are measured against (issue #36, `bench_core.py --bare`).

Each is the learner with nothing else: the map's moves in flat tables (made before timing by the real
environment's ``transition``, so it is the same map and the same rewards), the Q-table one dense array, no action
discovery, no metrics, no greedy rollouts, no checkpoints, numpy's global generator. ``sarsa_loop`` is tabular
Sarsa over the 8 moves of navigation; ``jal_loop`` two Joint Action Learners on box pushing's 3 x 3 joint pushes,
each agent with its own Q over the joint action and its counts of the other's choices, choosing epsilon-greedy on
expected value, as adrl/learners/jal.py does. Both break ties at random and start Q at Phi (``q_init: state``).
"""

from __future__ import annotations

import math
import time

import numba
import numpy as np

from adrl.experiments.runner import build_run
from adrl.maps import potential

inline = numba.njit(cache=True, nogil=True, inline="always")
compiled = numba.njit(cache=True, nogil=True)


@inline
def _argmax_random_ties(values: np.ndarray) -> int:
    best, pick, ties = values[0], 0, 1
    for a in range(1, values.size):
        if values[a] > best:
            best, pick, ties = values[a], a, 1
        elif values[a] == best:
            ties += 1
            if np.random.randint(ties) == 0:
                pick = a
    return pick


@inline
def _choose(values: np.ndarray, epsilon: float) -> int:
    if np.random.random() < epsilon:
        return np.random.randint(values.size)
    return _argmax_random_ties(values)


@compiled
def sarsa_loop(target: np.ndarray, reward: np.ndarray, discount: np.ndarray, start: int, goal: int, q0: np.ndarray,
               episodes: int, max_decisions: int, alpha: float, epsilon: float, seed: int) -> int:
    """Tabular Sarsa(0); the decisions it made."""
    np.random.seed(seed)
    q = q0.copy()
    decisions = 0
    for _ in range(episodes):
        s = start
        a = _choose(q[s], epsilon)
        for _ in range(max_decisions):
            s2, r = target[s, a], reward[s, a]
            decisions += 1
            if s2 == goal:
                q[s, a] += alpha * (r - q[s, a])
                break
            a2 = _choose(q[s2], epsilon)
            q[s, a] += alpha * (r + discount[s, a] * q[s2, a2] - q[s, a])
            s, a = s2, a2
    return decisions


@inline
def _jal_choose(q: np.ndarray, counts: np.ndarray, agent: int, s: int, epsilon: float, ev: np.ndarray) -> int:
    """Epsilon-greedy on sum_b Q(s, own, b) P(b | s), P from the counts of the other's choices."""
    if np.random.random() < epsilon:
        return np.random.randint(ev.size)
    total = counts[s].sum()
    for own in range(ev.size):
        value = 0.0
        for other in range(counts.shape[1]):
            value += (q[s, own, other] if agent == 0 else q[s, other, own]) * counts[s, other]
        ev[own] = value / total
    return _argmax_random_ties(ev)


@compiled
def jal_loop(target: np.ndarray, reward: np.ndarray, discount: np.ndarray, start: int, goal: int, q0: np.ndarray,
             episodes: int, max_decisions: int, alpha: float, epsilon: float, seed: int) -> int:
    """Two JAL agents over joint pushes (a0, a1); the joint decisions they made."""
    np.random.seed(seed)
    q = [q0.copy(), q0.copy()]
    counts = [np.ones((q0.shape[0], q0.shape[2])), np.ones((q0.shape[0], q0.shape[1]))]
    ev = np.empty(q0.shape[1])
    decisions = 0
    for _ in range(episodes):
        s = start
        a0, a1 = _jal_choose(q[0], counts[0], 0, s, epsilon, ev), _jal_choose(q[1], counts[1], 1, s, epsilon, ev)
        for _ in range(max_decisions):
            s2, r = target[s, a0, a1], reward[s, a0, a1]
            counts[0][s, a1] += 1
            counts[1][s, a0] += 1
            decisions += 1
            if s2 == goal:
                for agent in range(2):
                    q[agent][s, a0, a1] += alpha * (r - q[agent][s, a0, a1])
                break
            b0, b1 = _jal_choose(q[0], counts[0], 0, s2, epsilon, ev), _jal_choose(q[1], counts[1], 1, s2, epsilon, ev)
            for agent in range(2):
                q[agent][s, a0, a1] += alpha * (r + discount[s, a0, a1] * q[agent][s2, b0, b1] - q[agent][s, a0, a1])
            s, a0, a1 = s2, b0, b1
    return decisions


def tables(config, map_spec: str) -> tuple[np.ndarray, ...]:
    """The map's moves as flat tables over corner indices y * (W + 1) + x: target, reward and discount per state
    and joint action (navigation: the 8 moves; two-agent box pushing: agent 0's 3 pushes x agent 1's), the start,
    the goal and Q0 = Phi, from the real environment's ``transition``."""
    env, _ = build_run(config, map_spec, config.variants[0], 0)
    width, height = env.tile_map.width + 1, env.tile_map.height + 1
    own = [env.task.initial_components(agent) for agent in range(env.task.num_agents)]
    shape = tuple(len(components) for components in own)
    states = width * height
    target = np.zeros((states, *shape), dtype=np.int64)
    reward, discount, q0 = np.zeros(target.shape), np.zeros(target.shape), np.zeros(target.shape)
    goal = env.tile_map.goal
    for y in range(height):
        for x in range(width):
            s = y * width + x
            for index in np.ndindex(*shape):
                joint = tuple(own[agent][i] for agent, i in enumerate(index))
                (tx, ty), r, distance = env.transition((x, y), joint)
                target[(s, *index)] = ty * width + tx
                reward[(s, *index)], discount[(s, *index)] = r, config.learner.gamma ** distance
                q0[(s, *index)] = 0.0 if (x, y) == goal else min(potential((x, y), goal), 1e9)
    start = env.tile_map.start
    return target, reward, discount, start[1] * width + start[0], goal[1] * width + goal[0], q0


def bare_rate(loop, config, map_spec: str, decisions_wanted: int) -> float:
    """Decisions per second of ``loop`` on the map (compiled and warmed first), episodes enough for about
    ``decisions_wanted`` decisions."""
    target, reward, discount, start, goal, q0 = tables(config, map_spec)
    args = (target, reward, discount, start, goal, q0)
    learner = config.learner
    warm = loop(*args, 20, config.max_decisions, learner.alpha, learner.epsilon, 1)
    per_episode = max(1, warm // 20)
    episodes = max(1, math.ceil(decisions_wanted / per_episode))
    started = time.perf_counter()
    decisions = loop(*args, episodes, config.max_decisions, learner.alpha, learner.epsilon, 0)
    return decisions / (time.perf_counter() - started)
