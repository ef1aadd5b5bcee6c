"""The cost oracle c(s, s') and Phi, compiled: the segment test of adrl/geometry.py over integers, the
callback to an agent's oracle client, and Phi compiled from its one definition (adrl/maps/tile_map.py).

``feasible`` is the only compiled segment test (both kernels and the agents' tables call ``cost``); it is
written over integers where the readable one uses fractions, and tests hold the two equal on the shipped
maps' segments (tests/core/test_geometry.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numba

from ..maps import tile_map
from .base import callback, inline, njit


@njit
def new_cost_cache() -> Any:
    """An empty c(s, s') cache (numba typed Dict, corner pair -> cost), made in compiled code: made from
    Python, numba compiles its constructor anew in every process (~0.1 s), cached here like any kernel."""
    return numba.typed.Dict.empty(numba.types.int64, numba.types.float64)


COMPILED = -1
"""The ``oracle`` argument of ``cost`` when the map is at hand (in-process kernels): the segment test runs
compiled. Any other value is a handle in ``ORACLES`` (an agent node asks its cost oracle service)."""
SHORT = 2
"""Segments at most this many tiles along each axis (an atomic move, two in a row) skip the cache."""
ORACLES: dict[int, Callable[[tuple[int, int], tuple[int, int]], float]] = {}
"""c(s, s') functions that compiled code calls back (the agent node's oracle client), by handle."""



def register_oracle(cost: Callable[[tuple[int, int], tuple[int, int]], float]) -> int:
    """A handle for ``cost`` that compiled code may call back."""
    handle = len(ORACLES)
    ORACLES[handle] = cost
    return handle


def _ask_oracle(handle: int, x0: int, y0: int, x1: int, y1: int) -> float:
    return float(ORACLES[handle]((x0, y0), (x1, y1)))


@njit
def blocked_point(obst: Any, width: Any, height: Any, xs: Any, ys: Any, scale: Any) -> Any:
    # tiles whose closure holds the point (xs/scale, ys/scale); blocked when all are obstacles
    if xs % scale == 0:
        c0, c1 = xs // scale - 1, xs // scale
    else:
        c0 = c1 = xs // scale
    if ys % scale == 0:
        r0, r1 = ys // scale - 1, ys // scale
    else:
        r0 = r1 = ys // scale
    for c in (c0, c1):
        for r in (r0, r1):
            if 0 <= c < width and 0 <= r < height and not obst[r, c]:
                return False
    return True


@njit
def feasible(obst: Any, width: Any, height: Any, x0: Any, y0: Any, x1: Any, y1: Any) -> Any:
    if not (0 <= x1 <= width and 0 <= y1 <= height and 0 <= x0 <= width and 0 <= y0 <= height):
        return False
    dx, dy = x1 - x0, y1 - y0
    scale = 2 * max(1, abs(dx)) * max(1, abs(dy))
    # every breakpoint t = i/|dx| or j/|dy| and every midpoint between them is k/scale for some k
    for k in range(scale + 1):  # noqa: SIM110 - compiled code: a loop, not a generator
        if blocked_point(obst, width, height, x0 * scale + dx * k, y0 * scale + dy * k, scale):
            return False
    return True


@njit
def cost(obst: Any, width: Any, height: Any, cache: Any, a: Any, b: Any, stride: Any, oracle: Any) -> Any:
    """c(s, s') between corner indices a = x * stride + y and b, memoised in ``cache``; a short segment on the
    map at hand is tested each time instead (SHORT: a few tile reads, cheaper than the typed Dict's lookup, which
    grew to a fifth of a decision on large maps: docs/performance.md, "Load and scale")."""
    x0, y0 = a // stride, a % stride
    x1, y1 = b // stride, b % stride
    if oracle == COMPILED and abs(x1 - x0) <= SHORT and abs(y1 - y0) <= SHORT:
        return math.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2) if feasible(obst, width, height, x0, y0, x1, y1) \
            else math.inf
    key = min(a, b) * 2147483648 + max(a, b)
    if key in cache:
        return cache[key]
    if oracle == COMPILED:
        value = math.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2) if feasible(obst, width, height, x0, y0, x1, y1) \
            else math.inf
    else:
        value = ask_oracle(oracle, x0, y0, x1, y1)
    cache[key] = value
    return value


@callback
def ask_oracle(oracle: Any, x0: Any, y0: Any, x1: Any, y1: Any) -> Any:
    with numba.objmode(value="float64"):
        value = _ask_oracle(oracle, x0, y0, x1, y1)
    return value



potential_of = inline(tile_map.potential)
"""Phi(s) = 1 / distance(s, goal), +inf at the goal: compiled from its one definition (states as tuples)."""


@inline
def phi(x: Any, y: Any, gx: Any, gy: Any) -> Any:
    return potential_of((x, y), (gx, gy))
