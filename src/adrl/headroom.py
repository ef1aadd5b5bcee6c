"""A map's headroom: how much shorter than the 8 atomic moves any path on it can be.

Discovery can at best replace atomic moves by straight feasible segments, so a
map leaves the paper's effect room to show only where the shortest path with any
feasible segment under c(s, s') is clearly shorter than the shortest path with
the 8 atomic moves. Both are exact shortest paths over the map's corners
(Dijkstra); for box pushing the corners are the box's positions, so the same
numbers hold for the box. A shortest path of straight segments around polygonal
obstacles bends only at obstacle corners (the map itself is convex), so the
segment search visits only those, the start and the goal.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from .geometry import CostOracle, State
from .maps import ATOMIC_MOVES, TileMap

HEADROOM_MAX_TILES = 10_000
"""`adrl map` and the figures compute the headroom by default only up to this size (100 x 100): the search
over obstacle corners grows with their square."""


@dataclass(frozen=True)
class Headroom:
    atomic: float
    """Shortest path length with the 8 atomic moves."""
    any_segment: float
    """Shortest path length with any feasible straight segment."""

    @property
    def ratio(self) -> float:
        return self.atomic / self.any_segment if self.any_segment > 0 else 1.0

    @property
    def percent(self) -> float:
        """The share of the atomic-move optimum that straight segments could save, in percent."""
        return (1.0 - self.any_segment / self.atomic) * 100.0 if math.isfinite(self.atomic) else 0.0

    def __str__(self) -> str:
        return (f"shortest path with the 8 atomic moves {self.atomic:.2f}, with any feasible segment "
                f"{self.any_segment:.2f}: headroom {self.percent:.1f}% (ratio {self.ratio:.3f})")


def shortest_path(start: State, goal: State, neighbours: Callable[[State], Iterable[tuple[State, float]]]) -> float:
    """Dijkstra from start to goal; +inf when the goal cannot be reached."""
    best = {start: 0.0}
    queue = [(0.0, start)]
    while queue:
        length, state = heapq.heappop(queue)
        if state == goal:
            return length
        if length > best.get(state, math.inf):
            continue
        for nxt, cost in neighbours(state):
            candidate = length + cost
            if candidate < best.get(nxt, math.inf):
                best[nxt] = candidate
                heapq.heappush(queue, (candidate, nxt))
    return math.inf


def headroom(tile_map: TileMap) -> Headroom:
    oracle = CostOracle(tile_map)
    bends = {tile_map.goal} | {(c + dx, r + dy) for c in range(tile_map.width) for r in range(tile_map.height)
                               if tile_map.is_obstacle(c, r) for dx in (0, 1) for dy in (0, 1)}

    def atomic(state: State) -> Iterable[tuple[State, float]]:
        for dx, dy in ATOMIC_MOVES:
            target = (state[0] + dx, state[1] + dy)
            cost = oracle(state, target)
            if math.isfinite(cost):
                yield target, cost

    def any_segment(state: State) -> Iterable[tuple[State, float]]:
        for target in bends:
            if target != state:
                cost = oracle(state, target)
                if math.isfinite(cost):
                    yield target, cost

    return Headroom(shortest_path(tile_map.start, tile_map.goal, atomic),
                    shortest_path(tile_map.start, tile_map.goal, any_segment))
