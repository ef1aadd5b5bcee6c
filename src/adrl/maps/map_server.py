"""ROS map_server maps (YAML + PGM) as tiles: one pixel per tile, free only where the cell is free.

The pixel -> occupancy rules are map_server's (nav2_map_server ``map_io``):
shade = pixel / maxval and occ = shade if ``negate`` else 1 - shade; then
``trinary`` (the default): occupied above occupied_thresh, free below
free_thresh, unknown between; ``scale``: the same ends, a value 1..99 between;
``raw``: the value round(shade * 255) itself when 0..100 (``negate`` is not
used), else unknown. A tile is free exactly when its cell is 0 (free);
occupied, unknown and every in-between value are obstacles, so a path never
goes where the map is unsure.

Robot maps are finer than tiles: ``tile_size`` (metres, a whole multiple of
``resolution``) groups k x k cells into one tile. A tile is an obstacle when
any of its cells blocks (``obstacle_fraction: 0``, the default) or when at
least that fraction of them does; a cell blocks when it is not free, except
that ``unknown: free`` lets unknown cells through (default ``obstacle``).
Edge tiles of an image that is not a multiple of k hold the cells there are.

Keys: map_server's (image, resolution, origin, negate, occupied_thresh,
free_thresh, mode) plus adrl's ``start`` and ``goal`` (tile corners [x, y]) or
``start_xy`` and ``goal_xy`` (metres in the map frame, rounded to the nearest
corner; origin's yaw is not applied, as map_server does not rotate the grid),
``tile_size``, ``obstacle_fraction``, ``unknown`` and an optional ``name``;
``image`` and ``resolution`` are required as in map_server. Images: PGM, PNG,
BMP (adrl.maps.images).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import MapError
from ..text_files import read_yaml
from .images import read_image
from .tile_map import FREE, OBSTACLE, TileMap
from .validate import validate_map

MODES = ("trinary", "scale", "raw")
UNKNOWN = ("obstacle", "free")
KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode", "name", "start", "goal",
        "start_xy", "goal_xy", "tile_size", "obstacle_fraction", "unknown")
DEFAULTS = {"occupied_thresh": 0.65, "free_thresh": 0.25, "negate": 0, "mode": "trinary", "origin": [0.0, 0.0, 0.0],
            "obstacle_fraction": 0.0, "unknown": "obstacle"}
OCC_FREE, OCC_OCCUPIED, OCC_UNKNOWN = 0, 100, -1
"""map_server's OccupancyGrid cell values."""


def load_map_server(path: Path) -> TileMap:
    """Turn a map_server map into tiles (the module docstring says how)."""
    meta = read_yaml(path, "map_server YAML", MapError)
    if not isinstance(meta, dict):
        raise MapError(f"{path}: expected a map_server YAML mapping with 'image', got {type(meta).__name__}")
    unknown = sorted(str(k) for k in meta if k not in KEYS)
    if unknown:
        raise MapError(f"{path}: unknown key {unknown[0]!r}; accepted are {', '.join(KEYS)}")
    for key in ("image", "resolution"):
        if key not in meta:
            raise MapError(f"{path}: missing key '{key}' (map_server keys plus start/goal corners)")
    for key in ("start", "goal"):
        if (key in meta) == (f"{key}_xy" in meta):
            raise MapError(f"{path}: missing key '{key}': give '{key}' (a tile corner [x, y]) or '{key}_xy' "
                           "(metres [x, y]), exactly one")
    meta = {**DEFAULTS, **meta}
    if not isinstance(meta["image"], str) or not meta["image"]:
        raise MapError(f"{path}: 'image' must be the image file's path, got {meta['image']!r}")
    resolution = _number(meta, "resolution", path)
    if not resolution > 0:
        raise MapError(f"{path}: 'resolution' must be > 0 (metres per pixel), got {meta['resolution']!r}")
    origin = meta["origin"]
    if not (isinstance(origin, list) and len(origin) == 3 and all(_is_number(v) for v in origin)):
        raise MapError(f"{path}: 'origin' must be [x, y, yaw] numbers, got {origin!r}")
    occupied, free = _number(meta, "occupied_thresh", path), _number(meta, "free_thresh", path)
    if not 0.0 <= free <= occupied <= 1.0:
        raise MapError(f"{path}: thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1, "
                       f"got {free}, {occupied}")
    negate = meta["negate"]
    if negate not in (0, 1) or isinstance(negate, bool):
        raise MapError(f"{path}: 'negate' must be 0 or 1, got {negate!r}")
    mode = meta["mode"]
    if not isinstance(mode, str) or mode.lower() not in MODES:
        raise MapError(f"{path}: 'mode' {mode!r} is not accepted; accepted are {', '.join(MODES)}")
    cells = tile_cells(meta, resolution, path)
    fraction = _number(meta, "obstacle_fraction", path)
    if not 0.0 <= fraction <= 1.0:
        raise MapError(f"{path}: 'obstacle_fraction' must be in [0, 1] (0: any blocking cell), got {fraction}")
    if meta["unknown"] not in UNKNOWN:
        raise MapError(f"{path}: 'unknown' {meta['unknown']!r} is not accepted; accepted are {', '.join(UNKNOWN)}")
    maxval, pixels, opaque = read_image(path.parent / meta["image"])
    values = occupancy(pixels, maxval, opaque, mode.lower(), bool(negate), occupied, free)
    blocking = (values != OCC_FREE) & ((values != OCC_UNKNOWN) | (meta["unknown"] == "obstacle"))
    obstacles = coarse_grain(blocking, cells, fraction)
    tile = resolution * cells
    corners = {key: _corner(meta[key], key, path) if key in meta else
               _metres(meta[f"{key}_xy"], f"{key}_xy", origin, tile, path) for key in ("start", "goal")}
    symbols = np.where(obstacles[::-1], ord(OBSTACLE), ord(FREE)).astype(np.uint8)  # bottom row first
    grain = f", {cells} x {cells} cells a tile" if cells > 1 else ""
    tile_map = TileMap(
        name=str(meta.get("name") or path.stem),
        rows=tuple(row.tobytes().decode("ascii") for row in symbols),
        start=corners["start"],
        goal=corners["goal"],
        description=f"map_server map {path.name} ({mode.lower()}, resolution {resolution} m{grain})",
        frame=(tile, float(origin[0]), float(origin[1])),
    )
    validate_map(tile_map, str(path))
    return tile_map


def occupancy(pixels: np.ndarray, maxval: int, opaque: np.ndarray, mode: str, negate: bool, occupied: float,
              free: float) -> np.ndarray:
    """map_server's cell values (0 free, 100 occupied, -1 unknown, 1..99 in scale mode), image rows top-first."""
    shade = pixels.astype(np.float64) / maxval
    if mode == "raw":
        value = np.round(shade * 255)
        return np.where(value <= OCC_OCCUPIED, value, OCC_UNKNOWN).astype(np.int16)
    occ = shade if negate else 1.0 - shade
    values = np.full(occ.shape, OCC_UNKNOWN, dtype=np.int16)
    values[occ > occupied] = OCC_OCCUPIED
    values[occ < free] = OCC_FREE
    if mode == "scale":
        between = (occ >= free) & (occ <= occupied)
        if occupied > free:
            values[between] = np.rint((occ[between] - free) / (occupied - free) * 100.0).astype(np.int16)
        values[~opaque] = OCC_UNKNOWN
    return values


def tile_cells(meta: dict[str, Any], resolution: float, path: Path) -> int:
    """Cells per tile side: tile_size / resolution, which must be a whole number."""
    if "tile_size" not in meta:
        return 1
    size = _number(meta, "tile_size", path)
    cells = round(size / resolution)
    if cells < 1 or not math.isclose(cells * resolution, size, rel_tol=1e-9, abs_tol=1e-12):
        raise MapError(f"{path}: 'tile_size' {size} m must be a whole multiple of the resolution {resolution} m")
    return cells


def coarse_grain(blocking: np.ndarray, cells: int, fraction: float) -> np.ndarray:
    """Obstacle tiles of k x k cells: any blocking cell (fraction 0) or at least ``fraction`` of them."""
    if cells == 1:
        return blocking
    rows, cols = -(-blocking.shape[0] // cells), -(-blocking.shape[1] // cells)
    padded = np.zeros((rows * cells, cols * cells), dtype=np.int32)
    present = np.zeros_like(padded)
    padded[:blocking.shape[0], :blocking.shape[1]] = blocking
    present[:blocking.shape[0], :blocking.shape[1]] = 1
    count = padded.reshape(rows, cells, cols, cells).sum(axis=(1, 3))
    size = present.reshape(rows, cells, cols, cells).sum(axis=(1, 3))
    return count > 0 if fraction == 0 else count >= fraction * size


def _metres(value: Any, key: str, origin: list[float], tile: float, path: Path) -> tuple[int, int]:
    if not (isinstance(value, list) and len(value) == 2 and all(_is_number(v) for v in value)):
        raise MapError(f"{path}: '{key}' must be [x, y] in metres, got {value!r}")
    return round((value[0] - origin[0]) / tile), round((value[1] - origin[1]) / tile)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _number(meta: dict[str, Any], key: str, path: Path) -> float:
    if not _is_number(meta[key]):
        raise MapError(f"{path}: '{key}' must be a number, got {meta[key]!r}")
    return float(meta[key])


def _corner(value: Any, key: str, path: Path) -> tuple[int, int]:
    if not (isinstance(value, list) and len(value) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
        raise MapError(f"{path}: '{key}' must be a corner [x, y] of integers, got {value!r}")
    return value[0], value[1]
