"""The cost oracle c(p, q) of a continuous plane: the swept segment, inflated by the robot's radius, against
the obstacles, with shapely's STRtree (docs/design.md, "Continuous maps").

A move p -> q is feasible when the robot's disc stays on the map at both ends (the map is convex, so then all
along) and no obstacle tile comes closer to the segment than the radius: touching at exactly the radius is
allowed, as touching an obstacle's edge is on tiles. c(p, q) is then the segment's length, else +inf. This is
the readable oracle; the compiled runs test segments with its twin (``segment_clear`` of compiled.py), held
equal to it by tests/core/test_continuous.py.
"""

from __future__ import annotations

import math

import numpy as np

from .plane import Plane, Point


class SegmentOracle:
    """c(p, q) on one plane (what the cost-oracle node serves for the continuous tasks)."""

    def __init__(self, plane: Plane) -> None:
        import shapely

        self._shapely = shapely
        self.plane = plane
        self._tiles = shapely.box(*plane.boxes.T) if len(plane.boxes) else np.empty(0, dtype=object)
        self._tree = plane.tree if len(plane.boxes) else None

    def __getstate__(self) -> dict[str, Plane]:
        """Pickled (checkpoints) as its plane: the index is built again."""
        return {"plane": self.plane}

    def __setstate__(self, state: dict[str, Plane]) -> None:
        self.__init__(state["plane"])  # type: ignore[misc]

    def feasible(self, p: Point, q: Point) -> bool:
        x0, y0, x1, y1 = self.plane.bounds
        r = self.plane.robot_radius
        for x, y in (p, q):
            if not (x0 + r <= x <= x1 - r and y0 + r <= y <= y1 - r):
                return False
        if self._tree is None:
            return True
        shapely = self._shapely
        path = shapely.Point(p) if p == q else shapely.LineString([p, q])
        near = self._tree.query(path, predicate="dwithin", distance=r)
        return not len(near) or bool(np.all(shapely.distance(path, self._tiles[near]) >= r))

    def __call__(self, p: Point, q: Point) -> float:
        return math.dist(p, q) if self.feasible(p, q) else math.inf
