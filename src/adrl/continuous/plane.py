"""The continuous plane of a map: obstacles in metres, a start point, a goal disc and the robot's radius.

The obstacles are the map's own: a text map's obstacle tiles as unit squares, a map_server map's tiles at its
``tile_size`` and ``origin`` (``TileMap.frame``), and the outside of the map. A position is a point (x, y) in
metres of the map frame; the robot is a disc of ``robot_radius`` around it (docs/design.md, "Continuous maps").
Every value is checked here, once, and a bad one is refused in one line naming it and what is accepted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ConfigError
from ..maps import TileMap

if TYPE_CHECKING:
    from shapely import Polygon, STRtree

Point = tuple[float, float]

GOAL_RADIUS = 0.5
"""The goal disc's radius when none is given, in metres (a text map's tile is one metre)."""
ROBOT_RADIUS = 0.1
"""The robot's (or the box's) radius when none is given, in metres."""
HEADINGS = 8
"""Atomic headings when none are given: K directions 2 pi k / K, the analogue of the 8 atomic tile moves."""
MAX_HEADINGS = 64
QUAD_SEGS = 4
"""Segments per quarter circle of a grown obstacle's round corner (the exact optimum's polygons, optimum.py)."""


@dataclass(frozen=True)
class Plane:
    """A map read as a continuous plane (the module docstring says how)."""

    name: str
    occupancy: np.ndarray = field(repr=False, compare=False)
    """The map's obstacle tiles as a bool array [row, col], row 0 at the bottom (``TileMap.obstacle_grid``)."""
    tile: float
    """Metres per tile."""
    origin: Point
    """Where tile corner (0, 0) is, in metres."""
    start: Point
    goal: Point
    goal_radius: float
    robot_radius: float
    step_length: float
    """The atomic actions' length, in metres."""
    headings: int

    @property
    def width(self) -> float:
        return self.occupancy.shape[1] * self.tile

    @property
    def height(self) -> float:
        return self.occupancy.shape[0] * self.tile

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x min, y min, x max, y max) of the map, in metres."""
        return self.origin[0], self.origin[1], self.origin[0] + self.width, self.origin[1] + self.height

    @property
    def atomic_actions(self) -> np.ndarray:
        """The K headings at the step length, as a (K, 2) array of displacements (dx, dy): heading k at angle
        2 pi k / K, so heading 0 points along +x."""
        angles = 2.0 * math.pi * np.arange(self.headings) / self.headings
        return np.stack([self.step_length * np.cos(angles), self.step_length * np.sin(angles)], axis=1)

    @cached_property
    def boxes(self) -> np.ndarray:
        """The obstacle tiles as an (n, 4) array of boxes (x0, y0, x1, y1) in metres, row by row."""
        rows, cols = np.nonzero(self.occupancy)
        x0 = self.origin[0] + cols * self.tile
        y0 = self.origin[1] + rows * self.tile
        return np.stack([x0, y0, x0 + self.tile, y0 + self.tile], axis=1).astype(np.float64)

    @cached_property
    def obstacles(self) -> Polygon:
        """The union of the obstacle tiles (a shapely geometry)."""
        import shapely

        return shapely.unary_union(shapely.box(*self.boxes.T)) if len(self.boxes) else shapely.Polygon()

    @cached_property
    def tree(self) -> STRtree:
        """The obstacle tiles in a shapely STRtree (the cost oracle's index)."""
        import shapely

        return shapely.STRtree(shapely.box(*self.boxes.T))

    def in_goal(self, point: Point) -> bool:
        return math.dist(point, self.goal) <= self.goal_radius


def plane_of(tile_map: TileMap, start_xy: Point | None = None, goal_xy: Point | None = None,
             goal_radius: float = GOAL_RADIUS, robot_radius: float = ROBOT_RADIUS, headings: int = HEADINGS,
             step_length: float | None = None) -> Plane:
    """The plane of ``tile_map``: the start and goal default to its start and goal corners (in metres), the
    step length to one tile. Refused in one line: non-positive radii or step length, a heading count outside
    3..64, a start or goal off the map or inside an obstacle (for the robot's radius), and a goal the robot
    cannot reach (the free space around the start does not meet the goal disc)."""
    tile, ox, oy = tile_map.frame
    for name, value in (("goal_radius", goal_radius), ("robot_radius", robot_radius)):
        _positive(name, value)
    step = tile if step_length is None else step_length
    _positive("step_length", step)
    if not (isinstance(headings, int) and not isinstance(headings, bool) and 3 <= headings <= MAX_HEADINGS):
        raise ConfigError(f"world.headings={headings!r} is out of range; accepted is a whole number 3..{MAX_HEADINGS}")
    start = _point("start_xy", start_xy, (ox + tile_map.start[0] * tile, oy + tile_map.start[1] * tile))
    goal = _point("goal_xy", goal_xy, (ox + tile_map.goal[0] * tile, oy + tile_map.goal[1] * tile))
    plane = Plane(tile_map.name, tile_map.obstacle_grid(), tile, (ox, oy), start, goal, float(goal_radius),
                  float(robot_radius), float(step), headings)
    for name, point in (("start_xy", start), ("goal_xy", goal)):
        _free_for_robot(plane, name, point)
    if plane.in_goal(start):
        raise ConfigError(f"world.start_xy={list(start)} is inside the goal disc (goal_xy {list(goal)}, "
                          f"goal_radius {goal_radius}); accepted is a start outside it")
    _reachable(plane)
    return plane


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0):
        raise ConfigError(f"world.{name}={value!r} is out of range; accepted is a number > 0 (metres)")


def _point(name: str, value: Point | None, default: Point) -> Point:
    if value is None:
        return float(default[0]), float(default[1])
    if not (len(value) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                                    for v in value)):
        raise ConfigError(f"world.{name}={value!r} is not accepted; accepted is [x, y] in metres")
    return float(value[0]), float(value[1])


def free_space(plane: Plane) -> Polygon:
    """Where the robot's centre may be: the map shrunk by the radius, less the obstacles grown by it (shapely's
    buffer, whose round corners are polygons with their vertices on the circle)."""
    import shapely

    x0, y0, x1, y1 = plane.bounds
    r = plane.robot_radius
    inner = shapely.box(x0 + r, y0 + r, x1 - r, y1 - r) if x1 - x0 > 2 * r and y1 - y0 > 2 * r else shapely.Polygon()
    return inner.difference(plane.obstacles.buffer(r, quad_segs=QUAD_SEGS)) if len(plane.boxes) else inner


def _free_for_robot(plane: Plane, name: str, point: Point) -> None:
    x0, y0, x1, y1 = plane.bounds
    r = plane.robot_radius
    if not (x0 + r <= point[0] <= x1 - r and y0 + r <= point[1] <= y1 - r):
        raise ConfigError(f"world.{name}={list(point)} is off the map for robot_radius {r}; accepted are points "
                          f"with x in [{x0 + r:g}, {x1 - r:g}] and y in [{y0 + r:g}, {y1 - r:g}] metres")
    if len(plane.boxes):
        import shapely

        if plane.obstacles.distance(shapely.Point(point)) < r:
            raise ConfigError(f"world.{name}={list(point)} is inside an obstacle for robot_radius {r}; accepted "
                              "are points at least the radius away from every obstacle tile")


def _reachable(plane: Plane) -> None:
    import shapely

    free = free_space(plane)
    parts = getattr(free, "geoms", [free])
    here = next((p for p in parts if p.covers(shapely.Point(plane.start))), None)
    if here is None or here.distance(shapely.Point(plane.goal)) > plane.goal_radius:
        raise ConfigError(f"world.goal_xy={list(plane.goal)} cannot be reached from start_xy {list(plane.start)} "
                          f"with robot_radius {plane.robot_radius}; accepted is a goal disc the free space around "
                          "the start meets (a smaller robot_radius or another goal)")
