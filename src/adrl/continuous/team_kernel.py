"""The compiled run of a pushing team on a continuous plane (team.py): JAL / JAL-AD (Claus & Boutilier's joint
action learners, the paper's section 4.3) with the continuous runs' linear approximator (features.py).

Every agent keeps its own weights over (state, joint action) features, its own counts of the other agents' pushes
per region and its own random stream; the team shares the sets, as the relayed discoveries make them equal. A
region's joint actions are the product of its agents' push sets (the tiles' joint tables). Per decision each agent
in turn picks its own push epsilon-greedy on the expected value sum_{a-i} Q_i(s, a_i, a-i) P(a-i | region), ties
at random; then each backs up its previous decision with Sarsa's target r + gamma^|D| Q_i(s, joint) after counting
the others' pushes; then the window ending at the previous state is tested once for the team (the test does not
depend on any agent's values) and each agent starts a new joint action at its own window value (per-action).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from ..kernels.base import greedy_due, njit, pcg64_double, write_metrics
from ..kernels.geometry import phi
from ..worlds.greedy import FAILED, NOT_EVALUATED, REACHED
from .features import PER_ACTION, displacement_key, feature, state_tile
from .kernel import (
    ALPHA,
    APPROX,
    EPSILON,
    EVERY,
    FINAL_WINDOW,
    GAMMA,
    GOAL_RADIUS,
    GX,
    GY,
    MASK,
    MAX_DECISIONS,
    OX,
    OY,
    RADIUS,
    SECTORS,
    STEP,
    SX,
    SY,
    TILE,
    TILE_WIDTH,
    TILINGS,
    TOTAL,
    point_key_of,
    region_of,
)
from .segments import move
from .team import BLOCKED_REWARD
from .team_discovery import KEY_BASE, N_AGENTS, NEW_TOTAL, TOTAL_STEPS, team_discover


@njit
def draw(rngs: Any, agent: Any) -> Any:
    return pcg64_double(rngs[agent])


@njit
def draw_index(rngs: Any, agent: Any, n: Any) -> Any:
    return min(int(draw(rngs, agent) * n), n - 1)


@njit
def joints_of(fp: Any, ip: Any, w: Any, axes: Any, counts_of: Any, rc: Any, rc_n: Any, c: Any, x: Any, y: Any,
              tx: Any, ty: Any, jidx: Any, qj: Any, strides: Any) -> Any:
    """Every joint action of region c (the product of its push sets, agent 0 varying slowest): features into
    ``jidx``, each agent's Q into ``qj``; returns how many."""
    n, tilings = ip[N_AGENTS], ip[TILINGS]
    for t in range(tilings):
        tx[t], ty[t] = state_tile(t, tilings, fp[TILE_WIDTH], x - fp[OX], y - fp[OY])
    total = 1
    for i in range(n - 1, -1, -1):
        strides[i] = total
        total *= rc_n[c, i]
    base = phi(x, y, fp[GX], fp[GY])
    for j in range(total):
        key, dx, dy = 0, 0.0, 0.0
        for i in range(n):
            push = rc[c, i, (j // strides[i]) % rc_n[c, i]]
            key += push * KEY_BASE ** i
            if axes[push] == 0:
                dx += counts_of[push] * fp[STEP]
            else:
                dy += counts_of[push] * fp[STEP]
        for t in range(tilings):
            akey = key if ip[APPROX] == PER_ACTION else displacement_key(t, tilings, ip[SECTORS], fp[STEP], dx, dy)
            jidx[j, t] = feature(t, tx[t], ty[t], akey, np.uint64(ip[MASK]))
        for i in range(n):
            q = base
            for t in range(tilings):
                q += w[i, jidx[j, t]]
            qj[i, j] = q
    return total


@njit
def expected_values(ip: Any, counts: Any, rc_n: Any, c: Any, agent: Any, total: Any, qj: Any, strides: Any,
                    ev: Any) -> Any:
    """sum_{a-i} Q_i(s, a_i, a-i) P(a-i | region) for each of ``agent``'s pushes (the others' pushes independent,
    each at its counted frequency), normalised over the joint actions listed."""
    n = ip[N_AGENTS]
    own = rc_n[c, agent]
    num, den = np.zeros(own), np.zeros(own)
    sums = np.zeros(n)
    for k in range(n):
        for s in range(rc_n[c, k]):
            sums[k] += counts[agent, c, k, s]
    for j in range(total):
        weight = 1.0
        for k in range(n):
            if k != agent:
                weight *= counts[agent, c, k, (j // strides[k]) % rc_n[c, k]] / sums[k]
        a = (j // strides[agent]) % own
        num[a] += weight * qj[agent, j]
        den[a] += weight
    for a in range(own):
        ev[a] = num[a] / den[a]
    return own


@njit
def choose(fp: Any, ip: Any, counts: Any, rc_n: Any, c: Any, total: Any, qj: Any, strides: Any, ev: Any, rngs: Any,
           agent: Any, greedy: Any) -> Any:
    """``agent``'s push slot: epsilon-greedy on the expected values, ties at random (greedy: the first best, no draw)."""
    own = expected_values(ip, counts, rc_n, c, agent, total, qj, strides, ev)
    if not greedy and draw(rngs, agent) < fp[EPSILON]:
        return draw_index(rngs, agent, own)
    best = ev[0]
    for a in range(1, own):
        if ev[a] > best:
            best = ev[a]
    if greedy:
        for a in range(own):
            if ev[a] == best:
                return a
    ties = 0
    for a in range(own):
        if ev[a] == best:
            ties += 1
    pick = 0 if ties == 1 else draw_index(rngs, agent, ties)
    for a in range(own):
        if ev[a] == best:
            if pick == 0:
                return a
            pick -= 1
    return -1


@njit
def team_move(occ: Any, fp: Any, axes: Any, counts_of: Any, rc: Any, c: Any, slots: Any, n: Any, x: Any,
              y: Any) -> Any:
    """(x, y, distance, reached, reward, |D|) of the team's pushes at (x, y)."""
    dx, dy = 0.0, 0.0
    for i in range(n):
        push = rc[c, i, slots[i]]
        if axes[push] == 0:
            dx += counts_of[push] * fp[STEP]
        else:
            dy += counts_of[push] * fp[STEP]
    nx, ny, distance, reached = move(occ, fp[TILE], fp[OX], fp[OY], fp[RADIUS], fp[GX], fp[GY], fp[GOAL_RADIUS],
                                     x, y, dx, dy)
    moved = dx != 0.0 or dy != 0.0
    reward = 1.0 if reached else (BLOCKED_REWARD if moved and distance == 0.0 else 0.0)
    return nx, ny, distance, reached, reward, math.sqrt(dx * dx + dy * dy)


@njit
def run(occ: Any, fp: Any, ip: Any, w: Any, axes: Any, counts_of: Any, keys: Any, rc: Any, rc_n: Any, counts: Any,
        counters: Any, rngs: Any, first_episode: Any, episodes: Any, out: Any, trail: Any) -> Any:
    """Episodes first_episode .. first_episode + episodes - 1 of the team (the module docstring says the steps)."""
    n, tilings = ip[N_AGENTS], ip[TILINGS]
    cap = ip[MAX_DECISIONS] + 2
    width = rc.shape[2] ** n
    xs, ys = np.empty(cap, np.float64), np.empty(cap, np.float64)
    rewards, durations, hist_phi = np.empty(cap), np.empty(cap), np.empty(cap)
    hist_idx = np.empty((cap, tilings), np.int64)
    pushes = np.empty((cap, n), np.int64)
    tx, ty = np.empty(tilings, np.int64), np.empty(tilings, np.int64)
    jidx, qj = np.empty((width, tilings), np.int64), np.empty((n, width))
    strides, slots, combined = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64)
    ev, scratch = np.empty(rc.shape[2]), np.empty(tilings, np.int64)
    step = fp[ALPHA] / tilings
    for episode in range(episodes):
        x, y = fp[SX], fp[SY]
        n_states, decisions, complexity = 0, 0, 0
        path, ret, last_reward = 0.0, 0.0, 0.0
        reached, truncated = False, False
        while True:
            xs[n_states], ys[n_states] = x, y
            if n_states > 0:
                rewards[n_states - 1] = last_reward
            n_states += 1
            if reached or truncated:
                if reached and n_states >= 2:
                    prev = n_states - 2
                    for agent in range(n):
                        now = hist_phi[prev]
                        for t in range(tilings):
                            now += w[agent, hist_idx[prev, t]]
                        for t in range(tilings):
                            w[agent, hist_idx[prev, t]] += step * (rewards[prev] - now)
                    counters[NEW_TOTAL] += team_discover(occ, fp, ip, w, axes, counts_of, keys, rc, rc_n, counts,
                                                         counters, xs, ys, rewards, pushes, hist_idx, hist_phi, prev,
                                                         True, tx, ty, scratch, combined)
                    if ip[FINAL_WINDOW]:
                        counters[NEW_TOTAL] += team_discover(occ, fp, ip, w, axes, counts_of, keys, rc, rc_n,
                                                             counts, counters, xs, ys, rewards, pushes, hist_idx,
                                                             hist_phi, n_states - 1, False, tx, ty, scratch, combined)
                break
            c = region_of(fp, ip, x, y)
            total = joints_of(fp, ip, w, axes, counts_of, rc, rc_n, c, x, y, tx, ty, jidx, qj, strides)
            for agent in range(n):
                slots[agent] = choose(fp, ip, counts, rc_n, c, total, qj, strides, ev, rngs, agent, False)
            j = 0
            for agent in range(n):
                j += slots[agent] * strides[agent]
                pushes[n_states - 1, agent] = rc[c, agent, slots[agent]]
                complexity += rc_n[c, agent]
            cur = n_states - 1
            hist_idx[cur] = jidx[j]
            hist_phi[cur] = phi(x, y, fp[GX], fp[GY])
            decisions += 1
            # --- learn: each agent counts the others' pushes and backs up its previous decision ---
            for agent in range(n):
                for k in range(n):
                    if k != agent:
                        counts[agent, c, k, slots[k]] += 1.0
            if n_states >= 2:
                prev = n_states - 2
                for agent in range(n):
                    now = hist_phi[prev]
                    for t in range(tilings):
                        now += w[agent, hist_idx[prev, t]]
                    target = rewards[prev] + fp[GAMMA] ** durations[prev] * qj[agent, j]
                    for t in range(tilings):
                        w[agent, hist_idx[prev, t]] += step * (target - now)
                counters[NEW_TOTAL] += team_discover(occ, fp, ip, w, axes, counts_of, keys, rc, rc_n, counts,
                                                     counters, xs, ys, rewards, pushes, hist_idx, hist_phi, prev,
                                                     True, tx, ty, scratch, combined)
            # --- the box moves ---
            x, y, distance, reached, last_reward, durations[cur] = team_move(occ, fp, axes, counts_of, rc, c, slots,
                                                                              n, x, y)
            path += distance
            ret += last_reward
            counters[TOTAL_STEPS] += 1
            truncated = not reached and decisions >= ip[MAX_DECISIONS]
        greedy_length, greedy_reached = 0.0, NOT_EVALUATED
        if greedy_due(first_episode + episode, ip[TOTAL], ip[EVERY]):
            greedy_length, greedy_reached, _ = rollout(occ, fp, ip, w, axes, counts_of, rc, rc_n, counts, rngs,
                                                       trail)
        write_metrics(out, episode, first_episode + episode, path, decisions, complexity, counters[NEW_TOTAL], ret,
                      counters[TOTAL_STEPS], not reached, greedy_length, greedy_reached, float(greedy_reached))
    return 0


@njit
def rollout(occ: Any, fp: Any, ip: Any, w: Any, axes: Any, counts_of: Any, rc: Any, rc_n: Any, counts: Any,
            rngs: Any, trail: Any) -> Any:
    """The team's greedy rollout: each agent's first push of highest expected value, until the goal (REACHED), a
    point the box has been at, a decision that moves nothing or the cap (FAILED)."""
    n, tilings = ip[N_AGENTS], ip[TILINGS]
    width = rc.shape[2] ** n
    tx, ty = np.empty(tilings, np.int64), np.empty(tilings, np.int64)
    jidx, qj = np.empty((width, tilings), np.int64), np.empty((n, width))
    strides, slots, ev = np.empty(n, np.int64), np.empty(n, np.int64), np.empty(rc.shape[2])
    seen = numba.typed.Dict.empty(numba.types.int64, numba.types.boolean)
    x, y, length, decisions = fp[SX], fp[SY], 0.0, 0
    trail[0, 0], trail[0, 1] = x, y
    seen[point_key_of(x, y)] = True
    while True:
        c = region_of(fp, ip, x, y)
        total = joints_of(fp, ip, w, axes, counts_of, rc, rc_n, c, x, y, tx, ty, jidx, qj, strides)
        for agent in range(n):
            slots[agent] = choose(fp, ip, counts, rc_n, c, total, qj, strides, ev, rngs, agent, True)
        x, y, distance, reached, _, _ = team_move(occ, fp, axes, counts_of, rc, c, slots, n, x, y)
        decisions += 1
        length += distance
        trail[decisions, 0], trail[decisions, 1] = x, y
        if reached:
            return length, REACHED, decisions + 1
        key = point_key_of(x, y)
        if distance == 0.0 or key in seen or decisions >= ip[MAX_DECISIONS]:
            return length, FAILED, decisions + 1
        seen[key] = True
