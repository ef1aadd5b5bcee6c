"""Tile maps: the text format, ROS map_server maps, validation, and the shipped maps.

A map is a grid of free (``.``) and obstacle (``#``) tiles with a start and a
goal tile corner (docs/design.md, "Geometry"). Every loader ends in
``validate_map``, and every failure is a MapError in one line naming the file,
the bad value and what is accepted (docs/design.md, "Bad input").
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..errors import MapError
from ..text_files import read_text
from .map_server import load_map_server
from .text_format import parse_map
from .tile_map import ATOMIC_MOVES, FREE, OBSTACLE, TileMap, potential
from .validate import DEFAULT_MAX_TILES, MAX_TILES_VARIABLE, reachable, validate_map

SHIPPED = ("g1", "g2", "box9", "four-rooms", "open", "office")
ROBOT_MAPS = ("office",)
"""The shipped maps that are map_server maps (a YAML beside its image), not text maps."""
MAP_SERVER_SUFFIXES = (".yaml", ".yml")

__all__ = [
    "ATOMIC_MOVES", "DEFAULT_MAX_TILES", "FREE", "MAX_TILES_VARIABLE", "OBSTACLE", "SHIPPED", "TileMap",
    "load_map", "load_map_server", "parse_map", "potential", "reachable", "resolve_map", "shipped_map",
    "validate_map",
]


def load_map(path: str | Path) -> TileMap:
    """Load a ``.map`` text file, or a ROS map_server ``.yaml`` (with its PGM image)."""
    path = Path(path)
    if not path.exists():
        raise MapError(f"map file not found: {path} (expected a .map text file or a map_server .yaml)")
    if path.suffix in MAP_SERVER_SUFFIXES:
        return load_map_server(path)
    return parse_map(read_text(path, "map file", MapError), str(path))


def shipped_map(name: str) -> TileMap:
    """One of the project's maps: g1, g2, four-rooms, open (navigation), box9 (box pushing), or office (a robot
    map: map_server YAML and PNG)."""
    if name.lower() not in SHIPPED:
        raise MapError(f"unknown shipped map {name!r}; shipped maps are {', '.join(SHIPPED)}")
    if name.lower() in ROBOT_MAPS:
        return load_map_server(Path(str(resources.files("adrl.data.maps").joinpath(f"{name.lower()}.yaml"))))
    text = resources.files("adrl.data.maps").joinpath(f"{name.lower()}.map").read_text()
    return parse_map(text, f"{name.lower()}.map")


def resolve_map(spec: str) -> TileMap:
    """A shipped map's name or a path to a map file."""
    return shipped_map(spec) if spec.lower() in SHIPPED else load_map(spec)
