"""Map validation: the size limit, start and goal on free corners, and a goal the atomic moves reach.

Reachability is a breadth-first search over the corner graph whose edges are
the feasible atomic moves (docs/design.md, "Geometry"), compiled with numba
and fed with the moves' feasibility computed for the whole map at once with
numpy, so a 2000 x 2000 map validates in a quarter of a second instead of minutes.
"""

from __future__ import annotations

import functools
import os
from typing import Any

import numpy as np

from ..errors import MapError
from ..geometry import State
from .tile_map import TileMap

MAX_TILES_VARIABLE = "ADRL_MAX_MAP_TILES"
DEFAULT_MAX_TILES = 4_000_000
"""Largest map accepted (width x height) unless ADRL_MAX_MAP_TILES says otherwise. Measured here
(benchmarks/bench_maps.py): 2000 x 2000 loads and validates in 0.25 s and peaks at 206 MB (the
interpreter with numpy and numba alone: ~140 MB), 3000 x 3000 in 0.5 s and 282 MB. Loading is not
what limits: the map goes out as one OccupancyGrid (1 byte a tile) and into every recording, and the
learners' tables grow with the states visited, so the default stops at the 2000 x 2000 the issue asked
to validate in seconds."""

def max_tiles() -> int:
    """The size limit in tiles (ADRL_MAX_MAP_TILES, default DEFAULT_MAX_TILES)."""
    raw = os.environ.get(MAX_TILES_VARIABLE, "")
    if not raw:
        return DEFAULT_MAX_TILES
    if not raw.isdigit() or int(raw) < 1:
        raise MapError(f"{MAX_TILES_VARIABLE}={raw!r} is not accepted; give a whole number of tiles >= 1")
    return int(raw)


def check_size(width: int, height: int, source: str) -> None:
    """Refuse an empty map or one over the size limit before its grid is read."""
    if width < 1 or height < 1:
        raise MapError(f"{source}: the map is {width} x {height}; a map needs at least 1 x 1 tiles")
    limit = max_tiles()
    if width * height > limit:
        raise MapError(f"{source}: the map is {width} x {height} = {width * height} tiles, over the limit of "
                       f"{limit} ({MAX_TILES_VARIABLE} raises it)")


MAX_IMAGE_CELLS = 25_000_000
"""Largest map image read (cells, before tile_size groups them into tiles): 5000 x 5000. Measured here:
a 4000 x 4000-cell PNG at tile_size 0.5 (from 0.05 m) becomes 400 x 400 tiles in 1.7 s, 452 MB peak."""


def check_image_size(width: int, height: int, source: str) -> None:
    """Refuse an empty image or one over MAX_IMAGE_CELLS before its pixels are read."""
    if width < 1 or height < 1:
        raise MapError(f"{source}: the image is {width} x {height}; a map needs at least 1 x 1 cells")
    if width * height > MAX_IMAGE_CELLS:
        raise MapError(f"{source}: the image is {width} x {height} = {width * height} cells, over the limit of "
                       f"{MAX_IMAGE_CELLS} cells")


def validate_map(tile_map: TileMap, source: str) -> None:
    """Refuse start/goal off the map or inside an obstacle, and an unreachable goal."""
    check_size(tile_map.width, tile_map.height, source)
    for key in ("start", "goal"):
        x, y = getattr(tile_map, key)
        if not (0 <= x <= tile_map.width and 0 <= y <= tile_map.height):
            raise MapError(
                f"{source}: {key} ({x}, {y}) is off the map; corners run over "
                f"0 <= x <= {tile_map.width}, 0 <= y <= {tile_map.height}"
            )
        if all(tile_map.is_obstacle(c, r) for c in (x - 1, x) for r in (y - 1, y)):
            raise MapError(f"{source}: {key} ({x}, {y}) is inside an obstacle (all its tiles are '#')")
    if tile_map.start == tile_map.goal:
        raise MapError(f"{source}: start and goal are the same corner {tile_map.start}")
    if not reachable_mask(tile_map, tile_map.start)[tile_map.goal[1], tile_map.goal[0]]:
        raise MapError(
            f"{source}: goal {tile_map.goal} cannot be reached from start {tile_map.start} with the 8 atomic moves"
        )


def reachable(tile_map: TileMap, start: State) -> set[State]:
    """Corners reachable from start with feasible atomic moves."""
    ys, xs = np.nonzero(reachable_mask(tile_map, start))
    return {(int(x), int(y)) for x, y in zip(xs, ys, strict=False)}


def reachable_mask(tile_map: TileMap, start: State) -> np.ndarray:
    """Bool array [y, x] over the (H+1) x (W+1) corners: reachable from start."""
    padded = np.ones((tile_map.height + 2, tile_map.width + 2), dtype=np.bool_)
    padded[1:-1, 1:-1] = tile_map.obstacle_grid()
    # a corner is blocked when its four tiles are obstacles; an axis move when the two tiles along its
    # edge are; a diagonal move when the tile it crosses is (geometry.point_blocked at its samples)
    corner = padded[:-1, :-1] & padded[:-1, 1:] & padded[1:, :-1] & padded[1:, 1:]
    horizontal = padded[:-1, 1:-1] & padded[1:, 1:-1]   # (x, y) -> (x + 1, y), shape (H + 1, W)
    vertical = padded[1:-1, :-1] & padded[1:-1, 1:]     # (x, y) -> (x, y + 1), shape (H, W + 1)
    tiles = padded[1:-1, 1:-1]                          # both diagonals across tile (x, y)
    return _compiled_search()(corner, horizontal, vertical, tiles, start[0], start[1]).astype(np.bool_)


@functools.cache
def _compiled_search() -> Any:
    """``_search`` compiled (cached on disk), on the first map checked: importing numba takes ~0.2 s, which
    every ``adrl`` command paid at start-up when it was compiled at import."""
    import numba

    return numba.njit(cache=True, nogil=True)(_search)


def _search(corner, horizontal, vertical, tiles, sx, sy):  # type: ignore[no-untyped-def]
    rows, cols = corner.shape
    seen = np.zeros((rows, cols), dtype=np.uint8)
    if corner[sy, sx]:
        return seen
    queue = np.empty(rows * cols, dtype=np.int64)
    head, tail = 0, 1
    queue[0] = sy * cols + sx
    seen[sy, sx] = 1
    while head < tail:
        y, x = divmod(queue[head], cols)
        head += 1
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = x + dx, y + dy
                if (dx == 0 and dy == 0) or nx < 0 or ny < 0 or nx >= cols or ny >= rows:
                    continue
                if seen[ny, nx] or corner[ny, nx]:
                    continue
                if dy == 0:
                    blocked = horizontal[y, min(x, nx)]
                elif dx == 0:
                    blocked = vertical[min(y, ny), x]
                else:
                    blocked = tiles[min(y, ny), min(x, nx)]
                if blocked:
                    continue
                seen[ny, nx] = 1
                queue[tail] = ny * cols + nx
                tail += 1
    return seen
