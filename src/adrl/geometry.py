"""The cost oracle c(s, s') (docs/design.md, "Geometry"): straight-segment feasibility on a tile map.

States are tile corners (x, y) with 0 <= x <= W and 0 <= y <= H. A segment is
feasible when no point of it lies in the open interior of the obstacles. The
obstacles are read as a region (the union of obstacle tiles, with the outside
of the map counting as obstacle): a point is blocked when every tile whose
closure contains it is an obstacle. So touching an obstacle's edge or corner is
allowed, squeezing between two diagonally touching obstacle tiles is allowed,
but sliding along the seam between two adjacent obstacle tiles (through a wall
two tiles thick) is not.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from fractions import Fraction
from typing import Protocol

State = tuple[int, int]


class Occupancy(Protocol):
    """What the segment test needs to know of a map."""

    @property
    def width(self) -> int: ...

    @property
    def height(self) -> int: ...

    def is_obstacle(self, col: int, row: int) -> bool:
        """True for obstacle tiles and for every tile outside the map."""
        ...


def _tile_range(coord: Fraction) -> Sequence[int]:
    """Indices of the tiles whose closure contains this coordinate."""
    if coord.denominator == 1:
        return (int(coord) - 1, int(coord))
    return (math.floor(coord),)


def point_blocked(occupancy: Occupancy, x: Fraction, y: Fraction) -> bool:
    """True when the point lies in the open interior of the obstacle region."""
    return all(
        occupancy.is_obstacle(col, row) for col in _tile_range(x) for row in _tile_range(y)
    )


def breakpoints(dx: int, dy: int) -> list[Fraction]:
    """Segment parameters t in [0, 1] where x or y crosses a grid line."""
    points = {Fraction(0), Fraction(1)}
    for d in (dx, dy):
        n = abs(d)
        points.update(Fraction(i, n) for i in range(1, n))
    return sorted(points)


def segment_feasible(occupancy: Occupancy, start: State, end: State) -> bool:
    """Exact test: is the straight segment start -> end free of the obstacle interior?

    Between consecutive grid-line crossings the segment stays in one tile (or on
    one edge), so testing the crossings and the midpoints between them is exact.
    """
    (x0, y0), (x1, y1) = start, end
    for x, y in (start, end):
        if not (0 <= x <= occupancy.width and 0 <= y <= occupancy.height):
            return False
    dx, dy = x1 - x0, y1 - y0
    ts = breakpoints(dx, dy)
    samples = ts + [(a + b) / 2 for a, b in itertools.pairwise(ts)]
    return not any(point_blocked(occupancy, x0 + t * dx, y0 + t * dy) for t in samples)


def distance(a: Sequence[float], b: Sequence[float]) -> float:
    """Euclidean distance between two points."""
    return math.sqrt((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2)  # correctly rounded, as in the kernel


class CostOracle:
    """c(s, s'): Euclidean length when the segment is feasible, else +inf. Cached."""

    def __init__(self, occupancy: Occupancy) -> None:
        self._occupancy = occupancy
        self._cache: dict[tuple[State, State], float] = {}

    def __call__(self, start: State, end: State) -> float:
        key = (start, end) if start <= end else (end, start)
        cost = self._cache.get(key)
        if cost is None:
            cost = distance(start, end) if segment_feasible(self._occupancy, start, end) else math.inf
            self._cache[key] = cost
        return cost

    def __len__(self) -> int:
        return len(self._cache)
