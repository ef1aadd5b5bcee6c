"""A pushing team's discovery in compiled code: the window test over joint actions and its split among the agents
(team.py's rule), and the run's library of pushes; team_kernel.py calls it once a decision."""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from ..kernels.base import njit
from ..kernels.discovery import potential_test, window_value
from ..kernels.geometry import phi
from .features import PER_ACTION, feature, state_tile
from .kernel import (
    APPROX,
    DELTA,
    GAMMA,
    GX,
    GY,
    MASK,
    MODE,
    OX,
    OY,
    RADIUS,
    STEP,
    TILE,
    TILE_WIDTH,
    TILINGS,
    point_key_of,
    region_of,
)
from .moves import SAME_ACTION
from .segments import segment_clear

N_AGENTS = 12
"""ip's slot for the team size (after kernel.py's)."""
COMP_N, NEW_TOTAL, TOTAL_STEPS, DROPPED = range(4)
KEY_BASE = 256
"""A joint action's key: sum of its pushes' ids times KEY_BASE^agent (a run holds at most KEY_BASE pushes)."""


@njit
def new_push_keys() -> Any:
    return numba.typed.Dict.empty(numba.types.int64, numba.types.int64)


@njit
def push_id(keys: Any, axes: Any, counts_of: Any, counters: Any, axis: Any, count: Any) -> Any:
    """The id of push (axis, count) in the run's library, added if new (-1 when the library is full)."""
    key = axis * 100000 + count + 50000
    if key in keys:
        return keys[key]
    if counters[COMP_N] == axes.shape[0]:
        return -1
    i = counters[COMP_N]
    axes[i], counts_of[i] = axis, count
    keys[key] = i
    counters[COMP_N] += 1
    return i


@njit
def add_push(ip: Any, rc: Any, rc_n: Any, counts: Any, c: Any, agent: Any, push: Any) -> Any:
    """Put ``push`` in ``agent``'s set of region c (every agent counts it from 1, as the tables do); 1 when it was
    new, 0 when it was there, -1 when the set is full."""
    for s in range(rc_n[c, agent]):
        if rc[c, agent, s] == push:
            return 0
    if rc_n[c, agent] == rc.shape[2]:
        return -1
    rc[c, agent, rc_n[c, agent]] = push
    for observer in range(ip[N_AGENTS]):
        counts[observer, c, agent, rc_n[c, agent]] = 1.0
    rc_n[c, agent] += 1
    return 1


@njit
def team_discover(occ: Any, fp: Any, ip: Any, w: Any, axes: Any, counts_of: Any, keys: Any, rc: Any, rc_n: Any,
                  counts: Any, counters: Any, xs: Any, ys: Any, rewards: Any, pushes: Any, hist_idx: Any,
                  hist_phi: Any, end: Any, q3_known: Any, tx: Any, ty: Any, scratch: Any, combined: Any) -> Any:
    """The window s1 -> s2 -> s3 = steps end-2 .. end for the team (kernel.discover's test over joint actions, and
    team.combine's split): the pushes it adds."""
    n, tilings = ip[N_AGENTS], ip[TILINGS]
    if ip[MODE] == 0 or end < 2:
        return 0
    x1, y1, x2, y2, x3, y3 = xs[end - 2], ys[end - 2], xs[end - 1], ys[end - 1], xs[end], ys[end]
    dx, dy = x3 - x1, y3 - y1
    if point_key_of(dx, dy) == 0:
        return 0
    sx, sy = 0.0, 0.0
    for i in range(n):
        a, b = pushes[end - 2, i], pushes[end - 1, i]
        if counts_of[a] == 0:
            axis, count = axes[b], counts_of[b]
        elif counts_of[b] == 0:
            axis, count = axes[a], counts_of[a]
        elif axes[a] == axes[b]:
            axis, count = axes[a], counts_of[a] + counts_of[b]
            if count == 0:
                axis = 0
        else:
            return 0  # team.combine: not expressible
        if axis == 0:
            sx += count * fp[STEP]
        else:
            sy += count * fp[STEP]
        combined[i] = push_id(keys, axes, counts_of, counters, axis, count)
        if combined[i] < 0:
            counters[DROPPED] += 1
            return 0
    if (sx - dx) ** 2 + (sy - dy) ** 2 >= (SAME_ACTION * fp[STEP]) ** 2:
        return 0  # a blocked step: the pushes do not make the displacement
    if not segment_clear(occ, fp[TILE], fp[OX], fp[OY], fp[RADIUS], x1, y1, x3, y3):
        return 0
    c1 = region_of(fp, ip, x1, y1)
    present = True
    for i in range(n):
        found = False
        for s in range(rc_n[c1, i]):
            if rc[c1, i, s] == combined[i]:
                found = True
        present = present and found
    if present:
        return 0
    c13 = math.sqrt(dx * dx + dy * dy)
    if ip[MODE] == 2 and not potential_test(fp[GAMMA], fp[DELTA], c13, phi(x3, y3, fp[GX], fp[GY]),
                                            math.sqrt((x2 - x1) ** 2 + (y2 - y1) ** 2), phi(x2, y2, fp[GX], fp[GY]),
                                            1.0, 1.0):
        return 0
    added = 0
    for i in range(n):
        grown = add_push(ip, rc, rc_n, counts, c1, i, combined[i])
        if grown < 0:
            counters[DROPPED] += 1
            return added
        added += grown
    if ip[APPROX] == PER_ACTION:
        # each agent starts the new joint action at its own window value, as each table does
        key = 0
        for i in range(n):
            key += combined[i] * KEY_BASE ** i
        for t in range(tilings):
            tx[t], ty[t] = state_tile(t, tilings, fp[TILE_WIDTH], x1 - fp[OX], y1 - fp[OY])
            scratch[t] = feature(t, tx[t], ty[t], key, np.uint64(ip[MASK]))
        for agent in range(n):
            q3 = hist_phi[end] if q3_known else 0.0
            if q3_known:
                for t in range(tilings):
                    q3 += w[agent, hist_idx[end, t]]
            target = window_value(rewards[end - 2], rewards[end - 1], fp[GAMMA], c13, q3)
            now = phi(x1, y1, fp[GX], fp[GY])
            for t in range(tilings):
                now += w[agent, scratch[t]]
            for t in range(tilings):
                w[agent, scratch[t]] += (target - now) / tilings
    return added


