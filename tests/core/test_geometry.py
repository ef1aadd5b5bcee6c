"""The segment test c(s, s'): symmetry, a brute-force reference, and the edge cases."""

from __future__ import annotations

import math
from fractions import Fraction

import pytest
from hypothesis import given, settings, strategies as st

from adrl.geometry import CostOracle, segment_feasible
from adrl.maps import TileMap


def make_map(rows_bottom_up: list[str]) -> TileMap:
    return TileMap("t", tuple(rows_bottom_up), (0, 0), (len(rows_bottom_up[0]), len(rows_bottom_up)))


def reference_feasible(m: TileMap, a: tuple[int, int], b: tuple[int, int]) -> bool:
    """Independent check by open sets: the segment meets the open interior of the obstacle
    region iff it meets an open obstacle square, the open seam shared by two obstacle tiles
    (outside counts as obstacle), or a corner all four of whose tiles are obstacles."""

    def hits_open_box(x0: Fraction, x1: Fraction, y0: Fraction, y1: Fraction) -> bool:
        # parameter interval of the segment strictly inside (x0, x1) x (y0, y1), possibly degenerate boxes
        lo, hi = Fraction(0), Fraction(1)
        for p, d, low, high in ((a[0], b[0] - a[0], x0, x1), (a[1], b[1] - a[1], y0, y1)):
            if low == high:  # a line x = low: need the coordinate to stay exactly on it
                if d != 0:
                    t = (low - p) / d
                    lo, hi = max(lo, t), min(hi, t)
                    if lo > hi:
                        return False
                    continue
                if p != low:
                    return False
                continue
            if d == 0:
                if not (low < p < high):
                    return False
                continue
            t0, t1 = sorted(((low - p) / Fraction(d), (high - p) / Fraction(d)))
            lo, hi = max(lo, t0), min(hi, t1)
            if lo >= hi:
                return False
        return lo <= hi

    w, h = m.width, m.height
    F = Fraction
    for c in range(-1, w + 1):
        for r in range(-1, h + 1):
            if not m.is_obstacle(c, r):
                continue
            if hits_open_box(F(c), F(c + 1), F(r), F(r + 1)):
                return False
            # open seam x = c+1 between (c, r) and (c+1, r), excluding its end points
            if (m.is_obstacle(c + 1, r) and hits_open_box(F(c + 1), F(c + 1), F(r), F(r + 1))
                    and hits_open_box(F(c + 1), F(c + 1), F(r) + F(1, 10**9), F(r + 1) - F(1, 10**9))):
                return False
            if m.is_obstacle(c, r + 1) and hits_open_box(F(c) + F(1, 10**9), F(c + 1) - F(1, 10**9), F(r + 1), F(r + 1)):
                return False
            if (all(m.is_obstacle(cc, rr) for cc in (c, c + 1) for rr in (r, r + 1))
                    and hits_open_box(F(c + 1), F(c + 1), F(r + 1), F(r + 1))):
                return False
    return True


maps = st.integers(2, 6).flatmap(
    lambda w: st.lists(st.text("..#", min_size=w, max_size=w), min_size=2, max_size=6)
)


@st.composite
def map_and_segment(draw):
    rows = draw(maps)
    m = make_map(rows)
    corner = st.tuples(st.integers(0, m.width), st.integers(0, m.height))
    return m, draw(corner), draw(corner)


@settings(max_examples=300, deadline=None)
@given(map_and_segment())
def test_symmetric(case):
    m, a, b = case
    assert segment_feasible(m, a, b) == segment_feasible(m, b, a)


@settings(max_examples=400, deadline=None)
@given(map_and_segment())
def test_agrees_with_reference(case):
    m, a, b = case
    assert segment_feasible(m, a, b) == reference_feasible(m, a, b)


def test_touching_a_corner_is_allowed():
    m = make_map(["....", ".#..", "...."])  # obstacle tile (1, 1)
    assert segment_feasible(m, (0, 0), (1, 1))  # ends on its corner
    assert segment_feasible(m, (0, 1), (4, 1))  # runs along its bottom edge
    assert segment_feasible(m, (1, 3), (3, 1))  # passes through its top-right corner diagonally
    assert not segment_feasible(m, (0, 0), (2, 2))  # crosses its interior


def test_between_diagonal_tiles_is_allowed_but_not_along_a_seam():
    diagonal = make_map(["#.", ".#"])  # rows bottom-up: (0,0) and (1,1) obstacles
    assert segment_feasible(diagonal, (0, 2), (2, 0))  # squeezes through the shared corner
    wall = make_map(["....", ".##.", ".##.", "...."])  # a 2 x 2 block of tiles (1..2, 1..2)
    assert not segment_feasible(wall, (2, 1), (2, 3)), "the seam inside a thick wall is interior"
    assert segment_feasible(wall, (1, 1), (3, 1)), "the boundary of the wall is not"
    assert not segment_feasible(make_map(["..", "##"]), (0, 2), (2, 2)), "nor is a wall's edge on the map boundary"


def test_map_boundary():
    m = make_map(["...", "..."])
    assert segment_feasible(m, (0, 0), (3, 0))  # along the outer edge
    assert not segment_feasible(m, (0, 0), (4, 0))  # leaves the map


def test_oracle_costs_and_caches():
    m = make_map(["...", ".#.", "..."])
    oracle = CostOracle(m)
    assert oracle((0, 0), (3, 1)) == math.hypot(3, 1)
    assert oracle((0, 0), (3, 3)) == math.inf
    assert oracle((3, 3), (0, 0)) == math.inf and len(oracle) == 2


@pytest.mark.parametrize("name", ["g1", "g2", "box9"])
def test_the_compiled_segment_test_equals_the_readable_one_on_the_shipped_maps(name):
    """kernels/geometry.feasible (integers) is the one compiled segment test: every segment of a shipped map
    from each corner to each corner within 4 tiles along each axis, and every 17th corner to every corner."""
    import numpy as np

    from adrl.kernels.geometry import feasible
    from adrl.maps import shipped_map

    m = shipped_map(name)
    obst = np.array([[ch == "#" for ch in row] for row in m.rows], dtype=np.bool_)
    corners = [(x, y) for x in range(m.width + 1) for y in range(m.height + 1)]
    pairs = [(a, b) for a in corners for b in corners if abs(a[0] - b[0]) <= 4 and abs(a[1] - b[1]) <= 4]
    pairs += [(a, b) for a in corners[::17] for b in corners]
    blocked = 0
    for a, b in pairs:
        expected = segment_feasible(m, a, b)
        assert feasible(obst, m.width, m.height, a[0], a[1], b[0], b[1]) == expected, (a, b)
        blocked += not expected
    assert blocked > 0, "blocked segments were exercised"
