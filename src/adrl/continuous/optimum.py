"""The exact shortest path of a continuous plane: from the start to where it first reaches the goal disc.

It is the shortest path in ``free_space(plane)`` (the map shrunk by the robot's radius, less the obstacles grown
by it), found on a visibility graph over the free space's reflex corners (the obstacles' convex corners) with
networkx's Dijkstra. The path bends only at those corners and ends on the goal disc's boundary: towards the
disc's centre where that leg is clear, else where the disc's circle meets the free space's boundary. The grown
obstacles' round corners are polygons inscribed in the circles (``QUAD_SEGS``), so the length is a lower bound
of the disc robot's true optimum, below it by well under 1% (docs/design.md, "Continuous maps").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ConfigError
from .plane import Plane, Point, free_space

if TYPE_CHECKING:
    from shapely import Polygon

_EPS = 1e-9
"""Metres of slack for the legs to the goal disc, whose end points are computed, not corners of the free space."""


@dataclass(frozen=True)
class Optimum:
    """The shortest path's length in metres and its points, from the start to the goal disc's boundary."""

    length: float
    points: tuple[Point, ...]


def shortest_path(plane: Plane) -> Optimum:
    """The optimum the learners' paths are measured against (the module docstring says how it is found)."""
    import networkx as nx
    import shapely

    start = np.asarray(plane.start, dtype=np.float64)
    centre = np.asarray(plane.goal, dtype=np.float64)
    radius = plane.goal_radius
    if math.dist(plane.start, plane.goal) <= radius:
        return Optimum(0.0, (plane.start,))
    free = _component(plane, free_space(plane))
    slack = free.buffer(_EPS, quad_segs=1, join_style="mitre")
    shapely.prepare(free)
    shapely.prepare(slack)

    corners, before, after = _reflex_corners(free)
    outside = np.hypot(*(corners - centre).T) >= radius  # a corner inside the disc comes after reaching it
    corners, before, after = corners[outside], before[outside], after[outside]
    n = len(corners)

    graph: Any = nx.Graph()
    graph.add_node("start")
    # corner to corner: only segments tangent at both ends can be legs of a shortest path
    i, j = np.triu_indices(n, k=1)
    keep = _tangent(corners[i], corners[j], before[i], after[i]) & _tangent(corners[j], corners[i], before[j], after[j])
    i, j = i[keep], j[keep]
    seen = _covers(free, corners[i], corners[j])
    graph.add_weighted_edges_from(
        (int(a), int(b), float(w)) for a, b, w in zip(i[seen], j[seen], np.hypot(*(corners[j] - corners[i])[seen].T), strict=True))
    # the start to the corners it sees, tangent at the corner
    if n:
        starts = np.broadcast_to(start, corners.shape)
        keep = np.flatnonzero(_tangent(corners, starts, before, after))
        seen = keep[_covers(free, starts[keep], corners[keep])]
        graph.add_weighted_edges_from(("start", int(k), float(math.dist(plane.start, corners[k]))) for k in seen)

    # the last legs: from the start or a corner to the goal disc's boundary
    ends: dict[Any, Point] = {}
    sources = np.vstack([start[None, :], corners])
    names: list[Any] = ["start", *range(n)]
    targets = _disc_points(free, centre, radius)
    for k, name in enumerate(names):
        length, end = _last_leg(slack, sources[k], centre, radius, targets)
        if end is not None:
            graph.add_edge(name, "goal", weight=length)
            ends[name] = end
    try:
        length, route = nx.single_source_dijkstra(graph, "start", "goal")
    except (nx.NetworkXNoPath, nx.NodeNotFound):
        raise ConfigError(f"map {plane.name!r}: no path from the start to the goal disc exists for robot_radius "
                          f"{plane.robot_radius}") from None
    points = [plane.start] + [(float(corners[k][0]), float(corners[k][1])) for k in route[1:-1]] + [ends[route[-2]]]
    return Optimum(float(length), tuple(points))


def _component(plane: Plane, free: Polygon) -> Polygon:
    """The part of the free space the start is in, since no path leaves it."""
    import shapely

    point = shapely.Point(plane.start)
    for part in getattr(free, "geoms", [free]):
        if part.covers(point):
            return part
    raise ConfigError(f"map {plane.name!r}: no path from the start to the goal disc exists for robot_radius "
                      f"{plane.robot_radius}")


def _reflex_corners(free: Polygon) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The free space's reflex corners with their ring neighbours, since a shortest path bends only there."""
    from shapely.geometry.polygon import orient

    free = orient(free, 1.0)
    rings = [free.exterior, *free.interiors]  # the free space on the left of every ring
    found: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    for ring in rings:
        here = np.asarray(ring.coords, dtype=np.float64)[:-1]
        if len(here) < 3:
            continue
        before, after = np.roll(here, 1, axis=0), np.roll(here, -1, axis=0)
        turn = _cross(here - before, after - here)
        scale = np.hypot(*(here - before).T) * np.hypot(*(after - here).T)
        reflex = turn < -1e-12 * scale  # a right turn: the obstacle's convex corner
        found.append((here[reflex], before[reflex], after[reflex]))
    if not found:
        empty = np.empty((0, 2))
        return empty, empty, empty
    return tuple(np.vstack([f[m] for f in found]) for m in range(3))  # type: ignore[return-value]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The z of a x b, row by row: which side b is of a."""
    return np.asarray(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0])


def _tangent(corner: np.ndarray, other: np.ndarray, before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Whether line corner-other keeps both ring neighbours on one side, since a taut path only wraps a corner."""
    d, b, a = other - corner, before - corner, after - corner
    scale = np.hypot(*d.T) ** 2 * np.hypot(*b.T) * np.hypot(*a.T)  # |s1 s2| at most, for a relative tolerance
    return np.asarray(_cross(d, b) * _cross(d, a) >= -1e-12 * scale)


def _covers(free: Polygon, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether each segment a-b lies in the closed free space (along its boundary counts)."""
    import shapely

    if not len(a):
        return np.zeros(0, dtype=bool)
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    return np.asarray(shapely.covers(free, lines), dtype=bool)


def _disc_points(free: Polygon, centre: np.ndarray, radius: float) -> np.ndarray:
    """Where the goal circle meets the free space's boundary: the other ends a blocked last leg can have."""
    from shapely.geometry.polygon import orient

    free = orient(free, 1.0)
    found = []
    for ring in [free.exterior, *free.interiors]:
        xy = np.asarray(ring.coords, dtype=np.float64)
        a, d = xy[:-1], xy[1:] - xy[:-1]
        f = a - centre
        qa, qb, qc = (d * d).sum(axis=1), 2.0 * (f * d).sum(axis=1), (f * f).sum(axis=1) - radius**2
        disc = qb * qb - 4.0 * qa * qc
        ok = (disc >= 0) & (qa > 0)
        root = np.sqrt(np.where(ok, disc, 0.0))
        for t in ((-qb - root) / np.where(ok, 2 * qa, 1.0), (-qb + root) / np.where(ok, 2 * qa, 1.0)):
            hit = ok & (t >= 0) & (t <= 1)
            found.append(a[hit] + t[hit, None] * d[hit])
    return np.vstack(found) if found else np.empty((0, 2))


def _last_leg(slack: Polygon, source: np.ndarray, centre: np.ndarray, radius: float,
              targets: np.ndarray) -> tuple[float, Point | None]:
    """The shortest clear leg from source to the goal circle (towards its centre if clear), None if none is."""
    away = float(math.dist(source, centre))
    nearest = centre + (source - centre) * (radius / away)
    ends = np.vstack([nearest[None, :], targets])
    lengths = np.hypot(*(ends - source).T)
    order = np.argsort(lengths, kind="stable")
    clear = _covers(slack, np.broadcast_to(source, ends.shape)[order], ends[order])
    if not clear.any():
        return math.inf, None
    k = order[int(np.argmax(clear))]
    return float(lengths[k]), (float(ends[k][0]), float(ends[k][1]))
