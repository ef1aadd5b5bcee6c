"""The exact optimum of a continuous plane (adrl.continuous.optimum): what the learners' paths are measured against."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely

from adrl.continuous.optimum import Optimum, shortest_path
from adrl.continuous.plane import Plane, free_space, plane_of
from adrl.errors import ConfigError
from adrl.maps import parse_map, shipped_map


def _field(rows: list[str], start: str = "1 1", goal: str = "19 8") -> str:
    return f"name: field\nstart: {start}\ngoal: {goal}\ngrid:\n" + "\n".join(rows)


OPEN = _field(["." * 20] * 20)
# a wall one tile wide at x in [10, 11], from the bottom edge up to y = 12 (the text's first row is the top)
WALL = _field(["." * 20] * 8 + ["." * 10 + "#" + "." * 9] * 12, goal="19 1")


def _in_free_space(plane: Plane, path: Optimum) -> bool:
    free = free_space(plane).buffer(1e-9)  # the last leg ends on a computed point of the goal circle
    return all(free.covers(shapely.LineString([a, b])) for a, b in zip(path.points, path.points[1:], strict=False))


def _polyline(path: Optimum) -> float:
    return sum(math.dist(a, b) for a, b in zip(path.points, path.points[1:], strict=False))


def test_open_field_optimum_is_the_straight_line_to_the_disc() -> None:
    plane = plane_of(parse_map(OPEN))
    path = shortest_path(plane)
    assert path.length == pytest.approx(math.dist(plane.start, plane.goal) - plane.goal_radius, abs=1e-9)
    assert path.points[0] == plane.start and len(path.points) == 2


def test_wall_forces_a_detour_in_free_space_ending_on_the_disc() -> None:
    plane = plane_of(parse_map(WALL))
    path = shortest_path(plane)
    straight = math.dist(plane.start, plane.goal) - plane.goal_radius
    r = plane.robot_radius
    # a feasible detour by hand: over the wall's top corners, each cleared diagonally by r * sqrt(2) > r
    a, b = (10 - r, 12 + r), (11 + r, 12 + r)
    detour = math.dist(plane.start, a) + math.dist(a, b) + math.dist(b, plane.goal) - plane.goal_radius
    assert straight + 1.0 < path.length <= detour
    assert path.points[0] == plane.start
    assert math.dist(path.points[-1], plane.goal) == pytest.approx(plane.goal_radius, abs=1e-9)
    assert _in_free_space(plane, path)
    assert path.length == pytest.approx(_polyline(path), abs=1e-9)


@pytest.mark.parametrize("name", ["g1", "g2"])
def test_shipped_maps_optimum_is_feasible_and_no_shorter_than_the_straight_line(name: str) -> None:
    plane = plane_of(shipped_map(name))
    path = shortest_path(plane)
    straight = math.dist(plane.start, plane.goal) - plane.goal_radius
    assert path.length >= straight - 1e-9
    assert path.points[0] == plane.start
    assert math.dist(path.points[-1], plane.goal) == pytest.approx(plane.goal_radius, abs=1e-9)
    assert _in_free_space(plane, path)
    assert path.length == pytest.approx(_polyline(path), abs=1e-9)
    if name == "g2":  # the start is inside a U whose closed end faces the goal: the way out is round it
        assert path.length > 1.3 * straight


def test_goal_disc_cut_by_an_obstacle_is_reached_where_the_circle_meets_it() -> None:
    # tile [4, 5] x [4, 5] hides the disc's nearest point from the start; the way round its right side (x = 5.1,
    # the tile grown by the radius) meets the goal circle at y = 5.25 - sqrt(0.5^2 - 0.1^2)
    text = _field(["." * 20] * 15 + ["....#" + "." * 15] + ["." * 20] * 4)
    plane = plane_of(parse_map(text), start_xy=(4.5, 1.0), goal_xy=(5.0, 5.25))
    path = shortest_path(plane)
    assert path.points[-1] == pytest.approx((5.1, 5.25 - math.sqrt(0.24)), abs=1e-9)
    assert _in_free_space(plane, path)
    assert path.length == pytest.approx(_polyline(path), abs=1e-9)


def test_unreachable_goal_is_refused_naming_the_map() -> None:
    plane = plane_of(parse_map(OPEN), goal_xy=(15.0, 15.0))
    grid = np.zeros_like(plane.occupancy)
    grid[13:17, 13:17] = True
    grid[14:16, 14:16] = False  # a closed ring of tiles round the goal corner (15, 15)
    walled = dataclasses.replace(plane, occupancy=grid)  # plane_of would refuse it itself
    with pytest.raises(ConfigError, match=r"'field'.*no path.*robot_radius"):
        shortest_path(walled)


def test_eight_headings_are_about_eight_percent_above_the_optimum_in_the_open() -> None:
    plane = plane_of(parse_map(OPEN))
    d = math.dist(plane.start, plane.goal)
    theta = math.atan2(plane.goal[1] - plane.start[1], plane.goal[0] - plane.start[0])
    assert 0 < theta < math.pi / 4
    # the best 8-heading path is a e_0 + b e_45 with a, b >= 0: a = d (cos - sin), b = d sin sqrt(2)
    eight = d * (math.cos(theta) - math.sin(theta)) + d * math.sin(theta) * math.sqrt(2)
    ratio = eight / (shortest_path(plane).length + plane.goal_radius)
    assert 1.07 < ratio < 1.09
