"""What a move does on a continuous plane, written once for every runtime (the compiled runs compile these very
functions; docs/design.md, "Continuous maps").

A decision at p with displacement d aims at q = p + d. If the segment p -> q enters the goal disc, the robot
stops where it enters (the goal is reached there: the path is not charged for the rest of the step), when the
segment up to that point is feasible. Otherwise it moves to q when p -> q is feasible, and stays at p when it
is not (blocked). Reward: 1 on reaching the goal, 0 otherwise, blocked or not.
"""

from __future__ import annotations

import math

NO_ENTRY = -1.0
QUANTUM = 1e-6
"""Positions and displacements that agree to a micrometre are the same (``quantize``): a discovered action
already in a set, a state a greedy rollout has been at."""
SAME_ACTION = 0.25
"""Two displacements closer than this many step lengths are one action: a window's displacement that near one
of s1's actions adds nothing (tiles need no such rule, their displacements are whole; without it every window
adds one, to the micrometre, and the sets never stop growing)."""


def goal_entry(px: float, py: float, qx: float, qy: float, gx: float, gy: float, radius: float) -> float:
    """The fraction t in [0, 1] of p -> q where the segment first meets the goal disc (0 when p is in it),
    or NO_ENTRY."""
    dx, dy = qx - px, qy - py
    fx, fy = px - gx, py - gy
    c = fx * fx + fy * fy - radius * radius
    if c <= 0.0:
        return 0.0
    a = dx * dx + dy * dy
    if a == 0.0:
        return NO_ENTRY
    b = 2.0 * (fx * dx + fy * dy)
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return NO_ENTRY
    t = (-b - math.sqrt(disc)) / (2.0 * a)
    return t if 0.0 <= t <= 1.0 else NO_ENTRY


def point_key(x: float, y: float) -> int:
    """One int64 for a point or a displacement, its coordinates in whole micrometres (QUANTUM; both within
    +-2147 m)."""
    return round(x / QUANTUM) * 4294967296 + round(y / QUANTUM)

