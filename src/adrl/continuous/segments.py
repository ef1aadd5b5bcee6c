"""The compiled twin of the cost oracle's segment test (oracle.py): the swept segment against the obstacle tiles
near it, in numba, for the compiled runs' every decision (a shapely call costs more than a whole decision).

The distance from a segment to a tile is computed as GEOS computes it (zero when they meet, else the least of
the four endpoint-to-segment distances of each tile edge), and compared with the radius as the oracle compares
it, so the two agree: tests/core/test_continuous.py holds them equal on random segments and on every decision
of real runs.
"""

from __future__ import annotations

import math
from typing import Any

from ..kernels.base import inline, njit
from .moves import NO_ENTRY, goal_entry

entry_of = inline(goal_entry)
"""The segment's first meeting with the goal disc, compiled from its one definition (moves.py)."""


@inline
def point_segment(px: Any, py: Any, ax: Any, ay: Any, bx: Any, by: Any) -> Any:
    """Distance from p to the segment a-b (GEOS's Distance::pointToSegment)."""
    if ax == bx and ay == by:
        return math.sqrt((px - ax) ** 2 + (py - ay) ** 2)
    len2 = (bx - ax) * (bx - ax) + (by - ay) * (by - ay)
    r = ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / len2
    if r <= 0.0:
        return math.sqrt((px - ax) ** 2 + (py - ay) ** 2)
    if r >= 1.0:
        return math.sqrt((px - bx) ** 2 + (py - by) ** 2)
    s = ((ay - py) * (bx - ax) - (ax - px) * (by - ay)) / len2
    return abs(s) * math.sqrt(len2)


@inline
def orientation(ax: Any, ay: Any, bx: Any, by: Any, cx: Any, cy: Any) -> Any:
    """The sign of the turn a -> b -> c (1 left, -1 right, 0 collinear)."""
    v = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    return 1 if v > 0.0 else (-1 if v < 0.0 else 0)


@inline
def segments_meet(ax: Any, ay: Any, bx: Any, by: Any, cx: Any, cy: Any, dx: Any, dy: Any) -> Any:
    """Whether the closed segments a-b and c-d share a point."""
    o1, o2 = orientation(ax, ay, bx, by, cx, cy), orientation(ax, ay, bx, by, dx, dy)
    o3, o4 = orientation(cx, cy, dx, dy, ax, ay), orientation(cx, cy, dx, dy, bx, by)
    if o1 != o2 and o3 != o4:
        return True
    return ((o1 == 0 and _on(ax, ay, bx, by, cx, cy)) or (o2 == 0 and _on(ax, ay, bx, by, dx, dy))
            or (o3 == 0 and _on(cx, cy, dx, dy, ax, ay)) or (o4 == 0 and _on(cx, cy, dx, dy, bx, by)))


@inline
def _on(ax: Any, ay: Any, bx: Any, by: Any, px: Any, py: Any) -> Any:
    return min(ax, bx) <= px <= max(ax, bx) and min(ay, by) <= py <= max(ay, by)


@inline
def segment_segment(ax: Any, ay: Any, bx: Any, by: Any, cx: Any, cy: Any, dx: Any, dy: Any) -> Any:
    """Distance between the segments a-b and c-d (GEOS's Distance::segmentToSegment)."""
    if segments_meet(ax, ay, bx, by, cx, cy, dx, dy):
        return 0.0
    return min(point_segment(ax, ay, cx, cy, dx, dy), point_segment(bx, by, cx, cy, dx, dy),
               point_segment(cx, cy, ax, ay, bx, by), point_segment(dx, dy, ax, ay, bx, by))


@inline
def segment_box(px: Any, py: Any, qx: Any, qy: Any, x0: Any, y0: Any, x1: Any, y1: Any) -> Any:
    """Distance from the segment p-q to the box [x0, x1] x [y0, y1] (0 when an end lies in it)."""
    if x0 <= px <= x1 and y0 <= py <= y1:
        return 0.0
    d = segment_segment(px, py, qx, qy, x0, y0, x1, y0)
    d = min(d, segment_segment(px, py, qx, qy, x1, y0, x1, y1))
    d = min(d, segment_segment(px, py, qx, qy, x1, y1, x0, y1))
    return min(d, segment_segment(px, py, qx, qy, x0, y1, x0, y0))


@njit
def segment_clear(occ: Any, tile: Any, ox: Any, oy: Any, radius: Any, px: Any, py: Any, qx: Any, qy: Any) -> Any:
    """SegmentOracle.feasible, compiled: the robot's disc on the map at both ends and every obstacle tile at
    least ``radius`` from the segment (``occ`` [row, col], row 0 at the bottom)."""
    rows, cols = occ.shape
    xmax, ymax = ox + cols * tile, oy + rows * tile
    if not (ox + radius <= px <= xmax - radius and oy + radius <= py <= ymax - radius):
        return False
    if not (ox + radius <= qx <= xmax - radius and oy + radius <= qy <= ymax - radius):
        return False
    c0 = max(0, math.floor((min(px, qx) - radius - ox) / tile) - 1)
    c1 = min(cols - 1, math.floor((max(px, qx) + radius - ox) / tile) + 1)
    r0 = max(0, math.floor((min(py, qy) - radius - oy) / tile) - 1)
    r1 = min(rows - 1, math.floor((max(py, qy) + radius - oy) / tile) + 1)
    for row in range(r0, r1 + 1):
        y0 = oy + row * tile
        for col in range(c0, c1 + 1):
            if occ[row, col]:
                x0 = ox + col * tile
                if segment_box(px, py, qx, qy, x0, y0, x0 + tile, y0 + tile) < radius:
                    return False
    return True


@njit
def move(occ: Any, tile: Any, ox: Any, oy: Any, radius: Any, gx: Any, gy: Any, goal_radius: Any, px: Any, py: Any,
         dx: Any, dy: Any) -> Any:
    """(x, y, distance moved, reached the goal) of the decision d at p (moves.py says the rule)."""
    qx, qy = px + dx, py + dy
    t = entry_of(px, py, qx, qy, gx, gy, goal_radius)
    if t != NO_ENTRY:
        ex, ey = px + t * dx, py + t * dy
        if segment_clear(occ, tile, ox, oy, radius, px, py, ex, ey):
            return ex, ey, math.sqrt((ex - px) ** 2 + (ey - py) ** 2), True
    if (dx != 0.0 or dy != 0.0) and segment_clear(occ, tile, ox, oy, radius, px, py, qx, qy):
        return qx, qy, math.sqrt(dx * dx + dy * dy), False
    return px, py, 0.0, False
