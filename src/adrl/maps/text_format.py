"""The ``.map`` text format.

One item per line, ``#`` starts a comment::

    name: G1
    start: 1 1          # tile corner (x, y), 0 <= x <= width, 0 <= y <= height
    goal: 19 19
    grid:               # the rows follow; the first row is the top (highest y)
    ....#####....
    .............

Grid symbols: ``.`` free tile, ``#`` obstacle tile (after ``grid:`` a ``#`` is
never a comment, so comments go above it). Every row has the same length, and
each of ``name``, ``start``, ``goal`` and ``grid`` appears at most once.
"""

from __future__ import annotations

import re
from pathlib import Path

from ..errors import MapError
from ..geometry import State
from .tile_map import FREE, OBSTACLE, TileMap
from .validate import check_size, validate_map

KEYS = ("name", "start", "goal", "grid")
_SYMBOLS = frozenset(FREE + OBSTACLE)
_INTEGER = re.compile(r"-?[0-9]+")


def parse_map(text: str, source: str = "<string>") -> TileMap:
    """Read the text format; errors name the file, line and what is accepted."""
    header: dict[str, str] = {}
    seen_at: dict[str, int] = {}
    comments: list[str] = []
    grid: list[tuple[int, str]] = []
    in_grid = False
    for number, raw in enumerate(text.splitlines(), start=1):
        where = f"{source}:{number}"
        if in_grid:
            row = raw.strip()  # inside the grid '#' is an obstacle, never a comment
            if not row:
                continue
            if not _SYMBOLS.issuperset(row):
                col = next(i for i, ch in enumerate(row) if ch not in _SYMBOLS) + 1
                raise MapError(
                    f"{where}, column {col}: unknown grid symbol {row[col - 1]!r}; "
                    f"accepted are {FREE!r} (free) and {OBSTACLE!r} (obstacle)"
                )
            if grid and len(row) != len(grid[0][1]):
                raise MapError(f"{where}: ragged grid, row has {len(row)} tiles but the first row has "
                               f"{len(grid[0][1])}")
            grid.append((number, row))
            continue
        line = raw.strip()
        if line.startswith("#"):
            comments.append(line[1:].strip())
            continue
        if not line:
            continue
        key, sep, value = line.partition(":")
        key, value = key.strip(), value.split("#", 1)[0].strip()
        if not sep or key not in KEYS:
            raise MapError(f"{where}: expected 'name:', 'start:', 'goal:' or 'grid:', got {line!r}")
        if key in seen_at:
            raise MapError(f"{where}: '{key}:' repeats line {seen_at[key]}; each key appears once")
        seen_at[key] = number
        if key == "grid":
            in_grid = True
        else:
            header[key] = value
    for key in ("start", "goal"):
        if key not in header:
            raise MapError(f"{source}: missing '{key}: x y' line")
    if not grid:
        raise MapError(f"{source}: no grid rows after 'grid:'")
    check_size(len(grid[0][1]), len(grid), source)
    tile_map = TileMap(
        name=header.get("name") or Path(source).stem,
        rows=tuple(row for _, row in reversed(grid)),
        start=_parse_corner(header["start"], "start", source),
        goal=_parse_corner(header["goal"], "goal", source),
        description="\n".join(comments),
    )
    validate_map(tile_map, source)
    return tile_map


def _parse_corner(value: str, key: str, where: str) -> State:
    parts = value.split()
    if len(parts) != 2 or not all(_INTEGER.fullmatch(p) for p in parts):
        raise MapError(f"{where}: '{key}' must be two integers 'x y', got {value!r}")
    return int(parts[0]), int(parts[1])
