"""A map's headroom: the shortest path with atomic moves against the shortest with any feasible segment."""

from __future__ import annotations

import math

from hypothesis import given, settings, strategies as st

from adrl.cli import main
from adrl.geometry import CostOracle
from adrl.headroom import headroom, shortest_path
from adrl.maps import TileMap


def test_an_empty_map_by_hand():
    """4 x 3 tiles from (0, 0) to (4, 3): three diagonals and a straight move, against the straight line."""
    room = headroom(TileMap("empty", ("....",) * 3, (0, 0), (4, 3)))
    assert math.isclose(room.atomic, 1 + 3 * math.sqrt(2))
    assert math.isclose(room.any_segment, 5.0)
    assert math.isclose(room.percent, (1 - 5 / (1 + 3 * math.sqrt(2))) * 100)


maps = st.tuples(st.integers(2, 5), st.integers(2, 5)).flatmap(lambda size: st.tuples(
    st.lists(st.text("..#", min_size=size[0], max_size=size[0]), min_size=size[1], max_size=size[1]),
    st.tuples(st.integers(0, size[0]), st.integers(0, size[1])),
    st.tuples(st.integers(0, size[0]), st.integers(0, size[1]))))


@settings(max_examples=60, deadline=None)
@given(maps)
def test_bending_only_at_obstacle_corners_loses_nothing(drawn):
    """The segment search visits obstacle corners only; a search over every corner finds the same length."""
    rows, start, goal = drawn
    tile_map = TileMap("random", tuple(rows), start, goal)
    oracle = CostOracle(tile_map)
    corners = [(x, y) for x in range(tile_map.width + 1) for y in range(tile_map.height + 1)]

    def every_corner(state):
        return ((c, oracle(state, c)) for c in corners if c != state and math.isfinite(oracle(state, c)))

    full = shortest_path(start, goal, every_corner)
    fast = headroom(tile_map).any_segment
    assert (math.isinf(full) and math.isinf(fast)) or math.isclose(full, fast)


def test_adrl_map_prints_the_headroom_of_every_shipped_map(capsys):
    expected = {"g1": ("27.80", "26.25", "5.6%"), "g2": ("24.73", "24.22", "2.1%"), "box9": ("11.07", "10.57", "4.6%")}
    for name, numbers in expected.items():
        assert main(["map", name]) == 0
        line = next(text for text in capsys.readouterr().out.splitlines() if text.startswith("# headroom"))
        assert all(n in line for n in numbers), line


BOUND = 100 * (1 - 1 / math.sqrt(4 - 2 * math.sqrt(2)))
"""Max of octile/Euclid is sqrt(4 - 2 sqrt 2) = 1.0824, at slope tan 22.5 = sqrt 2 - 1: headroom 7.612%."""


@settings(max_examples=80, deadline=None)
@given(maps)
def test_no_map_has_more_headroom_than_a_leg_at_22_5_degrees(drawn):
    """Issue #14 asks for maps with >= 8% headroom; on unit tiles none exists: every straight leg is matched by an
    atomic staircase at most octile/Euclid = 1.0824 times longer, so headroom < 1 - 1/1.0824 = 7.61%."""
    rows, start, goal = drawn
    tile_map = TileMap("random", tuple(rows), start, goal)
    room = headroom(tile_map)
    if math.isfinite(room.atomic) and room.any_segment > 0:
        assert room.percent <= BOUND + 1e-9


def test_the_bound_is_nearly_reached_on_an_open_map():
    """A 12 x 5 displacement (slope 0.417, close to tan 22.5 = 0.414) on an empty map: 7.6%."""
    room = headroom(TileMap("open", ("." * 12,) * 5, (0, 0), (12, 5)))
    assert math.isclose(room.any_segment, 13.0) and BOUND - 0.01 < room.percent <= BOUND
