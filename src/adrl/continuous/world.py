"""The readable continuous world: a move and the discovery test on a plane, with the shapely oracle (the
Gymnasium world and the nodes step this; the compiled runs step their twin, segments.move and kernel.discover,
and tests hold the two equal).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from ..maps import potential
from ..worlds.discovery import passes_potential_test
from .moves import NO_ENTRY, SAME_ACTION, goal_entry, point_key
from .oracle import SegmentOracle
from .plane import Plane, Point
from .plane_task import PlaneTask

Displacement = tuple[float, float]


class Outcome:
    """Where a decision ended, how far it went and whether it reached the goal."""

    __slots__ = ("distance", "point", "reached")

    def __init__(self, point: Point, distance: float, reached: bool) -> None:
        self.point, self.distance, self.reached = point, distance, reached

    def __iter__(self):  # type: ignore[no-untyped-def]
        return iter((self.point, self.distance, self.reached))


def move(oracle: SegmentOracle, p: Point, d: Displacement) -> Outcome:
    """The decision d at p (moves.py says the rule; segments.move is its compiled twin)."""
    plane = oracle.plane
    q = (p[0] + d[0], p[1] + d[1])
    t = goal_entry(p[0], p[1], q[0], q[1], plane.goal[0], plane.goal[1], plane.goal_radius)
    if t != NO_ENTRY:
        e = (p[0] + t * d[0], p[1] + t * d[1])
        if oracle.feasible(p, e):
            return Outcome(e, math.sqrt((e[0] - p[0]) ** 2 + (e[1] - p[1]) ** 2), True)
    if (d[0] != 0.0 or d[1] != 0.0) and oracle.feasible(p, q):
        return Outcome(q, math.sqrt(d[0] * d[0] + d[1] * d[1]), False)
    return Outcome(p, 0.0, False)


@dataclass
class ActionLibrary:
    """The actions of every state: the K headings everywhere, and each discovered displacement in the region
    (a square one step length wide) of the state it was found at, or everywhere (``everywhere``)."""

    plane: Plane | PlaneTask
    """The plane, or the task an agent knows of it (its extent and headings are all this uses)."""
    everywhere: bool = False
    found: dict[int, list[Displacement]] = field(default_factory=dict)
    """Discovered displacements by region, in the order found."""
    total: int = 0
    distinct: dict[int, Displacement] = field(default_factory=dict)
    """Every displacement discovered, as first found, by its micrometre key (``point_key``): one found again, in
    another region or another order of the same sum, is that one (so its bits, and the approximator's action
    id, are the first finding's)."""
    headings: list[Displacement] = field(init=False, repr=False)
    """The atomic actions, as the plane computes them (every region has them first)."""

    def __post_init__(self) -> None:
        self.headings = [(float(dx), float(dy)) for dx, dy in self.plane.atomic_actions.tolist()]

    def region(self, p: Point) -> int:
        if self.everywhere:
            return 0
        plane = self.plane
        ncx = max(1, math.ceil(plane.width / plane.step_length))
        ncy = max(1, math.ceil(plane.height / plane.step_length))
        cx = min(max(math.floor((p[0] - plane.origin[0]) / plane.step_length), 0), ncx - 1)
        cy = min(max(math.floor((p[1] - plane.origin[1]) / plane.step_length), 0), ncy - 1)
        return cx * ncy + cy

    def actions(self, p: Point) -> list[Displacement]:
        """Headings first, then p's region's discoveries in the order found."""
        return self.headings + self.found.get(self.region(p), [])

    def size(self, p: Point) -> int:
        """How many actions p has: |A_t(p)|, what the sample complexity sums."""
        return self.plane.headings + len(self.found.get(self.region(p), ()))

    def has_near(self, p: Point, d: Displacement) -> bool:
        near = (SAME_ACTION * self.plane.step_length) ** 2
        return any((a[0] - d[0]) ** 2 + (a[1] - d[1]) ** 2 < near for a in self.actions(p))

    def add(self, p: Point, d: Displacement) -> Displacement:
        """Offer ``d`` at p's region (as first found anywhere); returns what was added."""
        d = self.distinct.setdefault(point_key(d[0], d[1]), d)
        self.found.setdefault(self.region(p), []).append(d)
        self.total += 1
        return d


def discover(feasible: Callable[[Point, Point], bool], library: ActionLibrary, mode: str, gamma: float,
             delta: float, s1: Point, s2: Point, s3: Point) -> Displacement | None:
    """The displacement s1 -> s3 when the window discovers it (kernel.py states the test), else None;
    ``feasible``: the cost oracle's verdict on a segment."""
    d = (s3[0] - s1[0], s3[1] - s1[1])
    if mode == "none" or point_key(d[0], d[1]) == 0 or not feasible(s1, s3):
        return None
    if library.has_near(s1, d):
        return None
    goal = library.plane.goal
    c13 = math.sqrt(d[0] * d[0] + d[1] * d[1])
    if mode == "potential" and not passes_potential_test(
            gamma, delta, c13, potential(s3, goal), math.sqrt((s2[0] - s1[0]) ** 2 + (s2[1] - s1[1]) ** 2),
            potential(s2, goal)):
        return None
    return d
