"""The compiled run of linear Sarsa / Sarsa-AD on a continuous plane: Algorithm 1 with tile-coded features
(features.py), its steps in the order of the tile kernel (adrl/kernels/navigation_run.py), numba on the hot path.

Per decision at p: the actions of p are the K headings and the discovered displacements of p's region (or of
every state, ``action_scope: everywhere``); each action's Q(p, a) = Phi(p) + sum of its T weights; epsilon-greedy
picks one, ties at random; the previous decision is backed up with Sarsa's target r + gamma^|d| Q(p, a); then
the window whose third state is the previous one is tested (discover, below); then the move (segments.move).

Discovery (Algorithm 1's lines 16-18, continuous): after s1 -> s2 -> s3, the displacement D = s3 - s1 is a new
action of s1's region when s3 != s1, the straight move s1 -> s3 is feasible, no action of s1 is within
SAME_ACTION step lengths of D (moves.py), and in 'potential' mode gamma^|D| Phi(s3) > (1 + delta) gamma^|s2 - s1| Phi(s2).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from ..kernels.base import greedy_due, index, inline, njit, uniform, write_metrics
from ..kernels.discovery import potential_test, window_value
from ..kernels.geometry import phi
from ..worlds.greedy import FAILED, NOT_EVALUATED, REACHED
from .features import PER_ACTION, displacement_key, feature, state_tile
from .moves import SAME_ACTION, point_key
from .segments import move, segment_clear

point_key_of = inline(point_key)

# fp: the plane and the learner's numbers
TILE, OX, OY, RADIUS, GX, GY, GOAL_RADIUS, SX, SY, STEP, ALPHA, GAMMA, EPSILON, DELTA, TILE_WIDTH, REGION = range(16)
# ip: the counts and codes
K, MODE, APPROX, TILINGS, SECTORS, MAX_DECISIONS, FINAL_WINDOW, NCX, NCY, MASK, EVERY, TOTAL = range(12)
# counters: what goes on from one part of a run to the next
LIB_N, NEW_TOTAL, TOTAL_STEPS, DROPPED = range(4)


@njit
def new_keys() -> Any:
    """An empty displacement -> action id table (made in compiled code, cached like any kernel)."""
    return numba.typed.Dict.empty(numba.types.int64, numba.types.int64)


@njit
def index_library(lib: Any, n: Any, lib_keys: Any, keys: Any, tilings: Any, sectors: Any, step: Any) -> Any:
    """The polar tiles of the library's first ``n`` actions, and the table that finds each by displacement."""
    for a in range(n):
        for t in range(tilings):
            lib_keys[a, t] = displacement_key(t, tilings, sectors, step, lib[a, 0], lib[a, 1])
        keys[point_key_of(lib[a, 0], lib[a, 1])] = a


@inline
def region_of(fp: Any, ip: Any, x: Any, y: Any) -> Any:
    if ip[NCX] * ip[NCY] == 1:
        return 0
    cx = min(max(math.floor((x - fp[OX]) / fp[REGION]), 0), ip[NCX] - 1)
    cy = min(max(math.floor((y - fp[OY]) / fp[REGION]), 0), ip[NCY] - 1)
    return cx * ip[NCY] + cy


@inline
def action_features(fp: Any, ip: Any, lib_keys: Any, tx: Any, ty: Any, action: Any, out: Any) -> Any:
    """The T weight indices of ``action`` at the state whose tiles are (tx, ty), into ``out``."""
    tilings = ip[TILINGS]
    for t in range(tilings):
        key = action if ip[APPROX] == PER_ACTION else lib_keys[action, t]
        out[t] = feature(t, tx[t], ty[t], key, np.uint64(ip[MASK]))


@inline
def value_of(w: Any, idx: Any, tilings: Any, base: Any) -> Any:
    q = base
    for t in range(tilings):
        q += w[idx[t]]
    return q


@inline
def decision_arrays(tilings: Any, width: Any) -> Any:
    """What one decision fills: the state's tile per tiling (x, y), the actions, their features and values."""
    return (np.empty(tilings, np.int64), np.empty(tilings, np.int64), np.empty(width, np.int64),
            np.empty((width, tilings), np.int64), np.empty(width, np.float64))


@njit
def values(fp: Any, ip: Any, w: Any, lib_keys: Any, sets: Any, set_n: Any, x: Any, y: Any, tx: Any, ty: Any,
           acts: Any, idx: Any, q: Any) -> Any:
    """The actions of p = (x, y) into ``acts`` (headings first, then its set in the order found), their
    features into ``idx`` and values into ``q``; returns how many there are."""
    tilings = ip[TILINGS]
    for t in range(tilings):
        tx[t], ty[t] = state_tile(t, tilings, fp[TILE_WIDTH], x - fp[OX], y - fp[OY])
    base = phi(x, y, fp[GX], fp[GY])
    c = region_of(fp, ip, x, y)
    n = ip[K] + set_n[c]
    for i in range(n):
        a = i if i < ip[K] else sets[c, i - ip[K]]
        acts[i] = a
        action_features(fp, ip, lib_keys, tx, ty, a, idx[i])
        q[i] = value_of(w, idx[i], tilings, base)
    return n


@njit
def discover(occ: Any, fp: Any, ip: Any, w: Any, lib: Any, lib_keys: Any, keys: Any, sets: Any, set_n: Any, counters: Any,
             xs: Any, ys: Any, rewards: Any, hist_idx: Any, hist_phi: Any, end: Any, q3_known: Any, tx: Any, ty: Any,
             scratch: Any) -> Any:
    """The window s1 -> s2 -> s3 = steps end-2 .. end; Q(s3, a3) from the history when ``q3_known`` (a3 was
    chosen), else 0 (s3 is the goal). Returns 1 when it adds an action."""
    if ip[MODE] == 0 or end < 2:
        return 0
    x1, y1, x2, y2, x3, y3 = xs[end - 2], ys[end - 2], xs[end - 1], ys[end - 1], xs[end], ys[end]
    dx, dy = x3 - x1, y3 - y1
    dkey = point_key_of(dx, dy)
    if dkey == 0 or not segment_clear(occ, fp[TILE], fp[OX], fp[OY], fp[RADIUS], x1, y1, x3, y3):
        return 0
    c1 = region_of(fp, ip, x1, y1)
    near = (SAME_ACTION * fp[STEP]) ** 2
    for i in range(ip[K] + set_n[c1]):
        a = i if i < ip[K] else sets[c1, i - ip[K]]
        if (lib[a, 0] - dx) ** 2 + (lib[a, 1] - dy) ** 2 < near:
            return 0
    known = keys[dkey] if dkey in keys else np.int64(-1)
    c13 = math.sqrt(dx * dx + dy * dy)
    if ip[MODE] == 2 and not potential_test(fp[GAMMA], fp[DELTA], c13, phi(x3, y3, fp[GX], fp[GY]),
                                            math.sqrt((x2 - x1) ** 2 + (y2 - y1) ** 2), phi(x2, y2, fp[GX], fp[GY]),
                                            1.0, 1.0):
        return 0
    if set_n[c1] == sets.shape[1] or (known < 0 and counters[LIB_N] == lib.shape[0]):
        counters[DROPPED] += 1
        return 0
    a = known
    if a < 0:
        a = counters[LIB_N]
        counters[LIB_N] += 1
        lib[a, 0], lib[a, 1] = dx, dy
        for t in range(ip[TILINGS]):
            lib_keys[a, t] = displacement_key(t, ip[TILINGS], ip[SECTORS], fp[STEP], dx, dy)
        keys[dkey] = a
    sets[c1, set_n[c1]] = a
    set_n[c1] += 1
    if ip[APPROX] == PER_ACTION and known < 0:
        # a new action starts where the tabular learners start it: Q(s1, a13) = r1 + r2 + gamma^c13 Q(s3, a3)
        q3 = value_of(w, hist_idx[end], ip[TILINGS], hist_phi[end]) if q3_known else 0.0
        target = window_value(rewards[end - 2], rewards[end - 1], fp[GAMMA], c13, q3)
        for t in range(ip[TILINGS]):
            tx[t], ty[t] = state_tile(t, ip[TILINGS], fp[TILE_WIDTH], x1 - fp[OX], y1 - fp[OY])
        action_features(fp, ip, lib_keys, tx, ty, a, scratch)
        now = value_of(w, scratch, ip[TILINGS], phi(x1, y1, fp[GX], fp[GY]))
        for t in range(ip[TILINGS]):
            w[scratch[t]] += (target - now) / ip[TILINGS]
    return 1



@njit
def run(occ: Any, fp: Any, ip: Any, w: Any, lib: Any, lib_keys: Any, keys: Any, sets: Any, set_n: Any,
        counters: Any, gen: Any, block: Any, pos: Any, first_episode: Any, episodes: Any, out: Any, trail: Any) -> Any:
    """Episodes first_episode .. first_episode + episodes - 1 (of ip[TOTAL]), a greedy rollout after those
    greedy_due names; every number that goes on between parts is in the arrays, so a run goes on in parts
    (checkpoints) with the same numbers."""
    cap = ip[MAX_DECISIONS] + 2
    tilings = ip[TILINGS]
    width = ip[K] + sets.shape[1]
    xs, ys = np.empty(cap, np.float64), np.empty(cap, np.float64)
    rewards = np.empty(cap, np.float64)
    hist_idx = np.empty((cap, tilings), np.int64)
    hist_phi = np.empty(cap, np.float64)
    durations = np.empty(cap, np.float64)
    tx, ty, acts, idx, q = decision_arrays(tilings, width)
    scratch = np.empty(tilings, np.int64)
    step = fp[ALPHA] / tilings
    for episode in range(episodes):
        x, y = fp[SX], fp[SY]
        n_states = 0
        path, ret, decisions, complexity = 0.0, 0.0, 0, 0
        reached, truncated = False, False
        last_reward = 0.0
        while True:
            xs[n_states], ys[n_states] = x, y
            if n_states > 0:
                rewards[n_states - 1] = last_reward
            n_states += 1
            if reached or truncated:
                if reached and n_states >= 2:
                    prev = n_states - 2
                    now = value_of(w, hist_idx[prev], tilings, hist_phi[prev])
                    for t in range(tilings):
                        w[hist_idx[prev, t]] += step * (rewards[prev] - now)
                    counters[NEW_TOTAL] += discover(occ, fp, ip, w, lib, lib_keys, keys, sets, set_n, counters, xs,
                                                    ys, rewards, hist_idx, hist_phi, prev, True, tx, ty, scratch)
                    if ip[FINAL_WINDOW]:
                        counters[NEW_TOTAL] += discover(occ, fp, ip, w, lib, lib_keys, keys, sets, set_n, counters,
                                                        xs, ys, rewards, hist_idx, hist_phi, n_states - 1, False,
                                                        tx, ty, scratch)
                break
            # --- act: epsilon-greedy over the actions of (x, y), random ties ---
            n = values(fp, ip, w, lib_keys, sets, set_n, x, y, tx, ty, acts, idx, q)
            if uniform(gen, block, pos) < fp[EPSILON]:
                i = index(gen, block, pos, n)
            else:
                best = q[0]
                for k in range(1, n):
                    if q[k] > best:
                        best = q[k]
                ties = 0
                for k in range(n):
                    if q[k] == best:
                        ties += 1
                pick = 0 if ties == 1 else index(gen, block, pos, ties)
                i = -1
                for k in range(n):
                    if q[k] == best:
                        if pick == 0:
                            i = k
                            break
                        pick -= 1
            a = acts[i]
            cur = n_states - 1
            hist_idx[cur] = idx[i]
            hist_phi[cur] = phi(x, y, fp[GX], fp[GY])
            decisions += 1
            complexity += n
            # --- learn: back up the previous decision with Q(p, a), then the window ending there ---
            if n_states >= 2:
                prev = n_states - 2
                now = value_of(w, hist_idx[prev], tilings, hist_phi[prev])
                target = rewards[prev] + fp[GAMMA] ** durations[prev] * q[i]
                for t in range(tilings):
                    w[hist_idx[prev, t]] += step * (target - now)
                counters[NEW_TOTAL] += discover(occ, fp, ip, w, lib, lib_keys, keys, sets, set_n, counters, xs, ys,
                                                rewards, hist_idx, hist_phi, prev, True, tx, ty, scratch)
            # --- the environment moves ---
            dx, dy = lib[a, 0], lib[a, 1]
            durations[cur] = math.sqrt(dx * dx + dy * dy)
            x, y, distance, reached = move(occ, fp[TILE], fp[OX], fp[OY], fp[RADIUS], fp[GX], fp[GY],
                                           fp[GOAL_RADIUS], x, y, dx, dy)
            path += distance
            last_reward = 1.0 if reached else 0.0
            ret += last_reward
            counters[TOTAL_STEPS] += 1
            truncated = not reached and decisions >= ip[MAX_DECISIONS]
        greedy_length, greedy_reached = 0.0, NOT_EVALUATED
        if greedy_due(first_episode + episode, ip[TOTAL], ip[EVERY]):
            greedy_length, greedy_reached, _ = rollout(occ, fp, ip, w, lib, lib_keys, sets, set_n, trail)
        write_metrics(out, episode, first_episode + episode, path, decisions, complexity, counters[NEW_TOTAL], ret,
                      counters[TOTAL_STEPS], not reached, greedy_length, greedy_reached, float(greedy_reached))
    return 0


@njit
def rollout(occ: Any, fp: Any, ip: Any, w: Any, lib: Any, lib_keys: Any, sets: Any, set_n: Any, trail: Any) -> Any:
    """The greedy rollout (adrl/worlds/greedy.py): the first action of highest value, from the start, until the
    goal (REACHED), a point it has been at, a blocked decision or the cap (FAILED). (length, outcome, points
    in ``trail``)."""
    tilings = ip[TILINGS]
    width = ip[K] + sets.shape[1]
    tx, ty, acts, idx, q = decision_arrays(tilings, width)
    seen = numba.typed.Dict.empty(numba.types.int64, numba.types.boolean)
    x, y, length, decisions = fp[SX], fp[SY], 0.0, 0
    trail[0, 0], trail[0, 1] = x, y
    seen[point_key_of(x, y)] = True
    while True:
        n = values(fp, ip, w, lib_keys, sets, set_n, x, y, tx, ty, acts, idx, q)
        i = 0
        for k in range(1, n):
            if q[k] > q[i]:
                i = k
        a = acts[i]
        x, y, distance, reached = move(occ, fp[TILE], fp[OX], fp[OY], fp[RADIUS], fp[GX], fp[GY], fp[GOAL_RADIUS],
                                       x, y, lib[a, 0], lib[a, 1])
        decisions += 1
        length += distance
        trail[decisions, 0], trail[decisions, 1] = x, y
        if reached:
            return length, REACHED, decisions + 1
        key = point_key_of(x, y)
        if distance == 0.0 or key in seen or decisions >= ip[MAX_DECISIONS]:
            return length, FAILED, decisions + 1
        seen[key] = True
