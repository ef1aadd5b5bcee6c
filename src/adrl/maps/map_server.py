"""ROS map_server maps (YAML + PGM) as tiles: one pixel per tile, free only where the cell is free.

The pixel -> occupancy rules are map_server's (nav2_map_server ``map_io``):
shade = pixel / maxval and occ = shade if ``negate`` else 1 - shade; then
``trinary`` (the default): occupied above occupied_thresh, free below
free_thresh, unknown between; ``scale``: the same ends, a value 1..99 between;
``raw``: the value round(shade * 255) itself when 0..100 (``negate`` is not
used), else unknown. A tile is free exactly when its cell is 0 (free);
occupied, unknown and every in-between value are obstacles, so a path never
goes where the map is unsure.

Keys: map_server's (image, resolution, origin, negate, occupied_thresh,
free_thresh, mode) plus adrl's ``start`` and ``goal`` corners [x, y] and an
optional ``name``; ``image`` and ``resolution`` are required as in map_server.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import MapError
from ..text_files import read_yaml
from .pgm import read_pgm
from .tile_map import FREE, OBSTACLE, TileMap
from .validate import validate_map

MODES = ("trinary", "scale", "raw")
KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode", "start", "goal", "name")
DEFAULTS = {"occupied_thresh": 0.65, "free_thresh": 0.25, "negate": 0, "mode": "trinary", "origin": [0.0, 0.0, 0.0]}


def load_map_server(path: Path) -> TileMap:
    """Turn a map_server map into tiles (the module docstring says how)."""
    meta = read_yaml(path, "map_server YAML", MapError)
    if not isinstance(meta, dict):
        raise MapError(f"{path}: expected a map_server YAML mapping with 'image', got {type(meta).__name__}")
    unknown = sorted(str(k) for k in meta if k not in KEYS)
    if unknown:
        raise MapError(f"{path}: unknown key {unknown[0]!r}; accepted are {', '.join(KEYS)}")
    for key in ("image", "resolution", "start", "goal"):
        if key not in meta:
            raise MapError(f"{path}: missing key '{key}' (map_server keys plus start/goal corners)")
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
    maxval, pixels = read_pgm(path.parent / meta["image"])
    free_cells = free_mask(pixels, maxval, mode.lower(), bool(negate), occupied, free)
    corners = {key: _corner(meta[key], key, path) for key in ("start", "goal")}
    symbols = np.where(free_cells[::-1], ord(FREE), ord(OBSTACLE)).astype(np.uint8)  # bottom row first
    tile_map = TileMap(
        name=str(meta.get("name") or path.stem),
        rows=tuple(row.tobytes().decode("ascii") for row in symbols),
        start=corners["start"],
        goal=corners["goal"],
        description=f"map_server map {path.name} ({mode.lower()}, resolution {resolution} m)",
    )
    validate_map(tile_map, str(path))
    return tile_map


def free_mask(pixels: np.ndarray, maxval: int, mode: str, negate: bool, occupied: float, free: float) -> np.ndarray:
    """True where map_server's cell value is 0 (free), for an image in rows top-first."""
    shade = pixels.astype(np.float64) / maxval
    if mode == "raw":
        return np.round(shade * 255) == 0
    occ = shade if negate else 1.0 - shade
    if mode == "trinary":
        return occ < free
    between = (occ >= free) & (occ <= occupied)
    scaled = np.rint((occ - free) / (occupied - free) * 100.0) if occupied > free else np.ones_like(occ)
    return (occ < free) | (between & (scaled == 0))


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
