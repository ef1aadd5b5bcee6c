"""Tile maps: the text format, ROS map_server maps, validation, and the shipped maps.

Text format (``.map``), one item per line, ``#`` starts a comment::

    name: G1
    start: 1 1          # tile corner (x, y), 0 <= x <= width, 0 <= y <= height
    goal: 19 19
    grid:               # the rows follow; the first row is the top (highest y)
    ....#####....
    .............

Grid symbols: ``.`` free tile, ``#`` obstacle tile (after ``grid:`` a ``#`` is
never a comment, so comments go above it). Every row has the same
length. A start or goal corner all of whose tiles are obstacles is "inside an
obstacle" and refused, and so is a goal the atomic moves cannot reach.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import yaml

from .errors import MapError
from .geometry import State, segment_feasible

FREE, OBSTACLE = ".", "#"
ATOMIC_MOVES: tuple[tuple[int, int], ...] = tuple(
    (dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)
)
SHIPPED = ("g1", "g2", "box9")


@dataclass(frozen=True)
class TileMap:
    """A W x H grid of square tiles with a start and a goal corner.

    ``rows[r][c]`` is tile column c, row r counted from the bottom (y = r).
    """

    name: str
    rows: tuple[str, ...]
    start: State
    goal: State
    description: str = ""
    _obstacles: frozenset[tuple[int, int]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        cells = frozenset(
            (c, r) for r, row in enumerate(self.rows) for c, ch in enumerate(row) if ch == OBSTACLE
        )
        object.__setattr__(self, "_obstacles", cells)

    @property
    def width(self) -> int:
        return len(self.rows[0])

    @property
    def height(self) -> int:
        return len(self.rows)

    def is_obstacle(self, col: int, row: int) -> bool:
        """True for obstacle tiles and for every tile outside the map."""
        if not (0 <= col < self.width and 0 <= row < self.height):
            return True
        return (col, row) in self._obstacles

    def to_text(self) -> str:
        """The map in the text format (``parse_map`` reads it back unchanged)."""
        lines = [f"# {line}" for line in self.description.splitlines()]
        lines += [f"name: {self.name}", f"start: {self.start[0]} {self.start[1]}",
                  f"goal: {self.goal[0]} {self.goal[1]}", "grid:"]
        lines += list(reversed(self.rows))
        return "\n".join(lines) + "\n"


def _parse_corner(value: str, key: str, where: str) -> State:
    parts = value.split()
    if len(parts) != 2 or not all(p.lstrip("-").isdigit() for p in parts):
        raise MapError(f"{where}: '{key}' must be two integers 'x y', got {value!r}")
    return int(parts[0]), int(parts[1])


def parse_map(text: str, source: str = "<string>") -> TileMap:
    """Read the text format; errors name the file, line and what is accepted."""
    header: dict[str, str] = {}
    comments: list[str] = []
    grid: list[tuple[int, str]] = []
    in_grid = False
    for number, raw in enumerate(text.splitlines(), start=1):
        where = f"{source}:{number}"
        if in_grid:
            row = raw.strip()  # inside the grid '#' is an obstacle, never a comment
            if not row:
                continue
            bad = sorted({ch for ch in row if ch not in (FREE, OBSTACLE)})
            if bad:
                col = next(i for i, ch in enumerate(row) if ch in bad) + 1
                raise MapError(
                    f"{where}, column {col}: unknown grid symbol {bad[0]!r}; "
                    f"accepted are {FREE!r} (free) and {OBSTACLE!r} (obstacle)"
                )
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
        if not sep or key not in ("name", "start", "goal", "grid"):
            raise MapError(
                f"{where}: expected 'name:', 'start:', 'goal:' or 'grid:', got {line!r}"
            )
        if key == "grid":
            in_grid = True
        else:
            header[key] = value
    for key in ("start", "goal"):
        if key not in header:
            raise MapError(f"{source}: missing '{key}: x y' line")
    if not grid:
        raise MapError(f"{source}: no grid rows after 'grid:'")
    width = len(grid[0][1])
    for number, row in grid:
        if len(row) != width:
            raise MapError(
                f"{source}:{number}: ragged grid, row has {len(row)} tiles but the first row has {width}"
            )
    tile_map = TileMap(
        name=header.get("name") or Path(source).stem,
        rows=tuple(row for _, row in reversed(grid)),
        start=_parse_corner(header["start"], "start", source),
        goal=_parse_corner(header["goal"], "goal", source),
        description="\n".join(comments),
    )
    validate_map(tile_map, source)
    return tile_map


def validate_map(tile_map: TileMap, source: str) -> None:
    """Refuse start/goal off the map or inside an obstacle, and an unreachable goal."""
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
    if tile_map.goal not in reachable(tile_map, tile_map.start):
        raise MapError(
            f"{source}: goal {tile_map.goal} cannot be reached from start {tile_map.start} with the 8 atomic moves"
        )


def reachable(tile_map: TileMap, start: State) -> set[State]:
    """Corners reachable from start with feasible atomic moves (breadth-first)."""
    seen, frontier = {start}, deque([start])
    while frontier:
        x, y = frontier.popleft()
        for dx, dy in ATOMIC_MOVES:
            nxt = (x + dx, y + dy)
            if nxt not in seen and segment_feasible(tile_map, (x, y), nxt):
                seen.add(nxt)
                frontier.append(nxt)
    return seen


def load_map(path: str | Path) -> TileMap:
    """Load a ``.map`` text file, or a ROS map_server ``.yaml`` (with its PGM image)."""
    path = Path(path)
    if not path.is_file():
        raise MapError(f"map file not found: {path} (expected a .map text file or a map_server .yaml)")
    if path.suffix in (".yaml", ".yml"):
        return load_map_server(path)
    return parse_map(path.read_text(), str(path))


def shipped_map(name: str) -> TileMap:
    """One of the project's maps: g1, g2 (navigation) or box9 (box pushing)."""
    if name.lower() not in SHIPPED:
        raise MapError(f"unknown shipped map {name!r}; shipped maps are {', '.join(SHIPPED)}")
    text = resources.files("adrl.data.maps").joinpath(f"{name.lower()}.map").read_text()
    return parse_map(text, f"{name.lower()}.map")


def resolve_map(spec: str) -> TileMap:
    """A shipped map's name or a path to a map file."""
    return shipped_map(spec) if spec.lower() in SHIPPED else load_map(spec)


# --- ROS map_server maps (YAML + PGM) -------------------------------------------------


def read_pgm(path: Path) -> tuple[int, int, int, list[int]]:
    """Read a binary (P5) or ASCII (P2) PGM: width, height, maxval, row-major pixels."""
    try:
        data = path.read_bytes()
    except OSError as err:
        raise MapError(f"cannot read map image {path}: {err.strerror}") from err
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:
        while pos < len(data) and data[pos : pos + 1].isspace():
            pos += 1
        if data[pos : pos + 1] == b"#":
            while pos < len(data) and data[pos : pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos : pos + 1].isspace():
            pos += 1
        if start == pos:
            raise MapError(f"{path}: truncated PGM header (expected 'P5 width height maxval')")
        tokens.append(data[start:pos])
    magic = tokens[0]
    if magic not in (b"P5", b"P2"):
        raise MapError(f"{path}: not a PGM image (magic {magic!r}; accepted are P5 and P2)")
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError as err:
        raise MapError(f"{path}: bad PGM header values {tokens[1:]!r}") from err
    count = width * height
    if magic == b"P5":
        if maxval > 255:
            raise MapError(f"{path}: 16-bit PGM (maxval {maxval}) is not supported; accepted maxval <= 255")
        body = data[pos + 1 : pos + 1 + count]
        pixels = list(body)
    else:
        pixels = [int(v) for v in data[pos:].split()][:count]
    if len(pixels) != count:
        raise MapError(f"{path}: PGM has {len(pixels)} pixels, header says {width} x {height} = {count}")
    return width, height, maxval, pixels


def load_map_server(path: Path) -> TileMap:
    """Turn a map_server map into tiles: one pixel per tile, occupied or unknown = obstacle.

    Accepts the map_server keys (image, resolution, origin, negate, occupied_thresh,
    free_thresh, mode) plus ``start`` and ``goal`` as tile corners [x, y].
    """
    try:
        meta = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise MapError(f"{path}: not valid YAML: {err}") from err
    if not isinstance(meta, dict):
        raise MapError(f"{path}: expected a map_server YAML mapping with 'image', got {type(meta).__name__}")
    for key in ("image", "start", "goal"):
        if key not in meta:
            raise MapError(f"{path}: missing key '{key}' (map_server keys plus start/goal corners)")
    occupied = float(meta.get("occupied_thresh", 0.65))
    free = float(meta.get("free_thresh", 0.25))
    if not 0.0 <= free <= occupied <= 1.0:
        raise MapError(f"{path}: thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1, got {free}, {occupied}")
    negate = int(meta.get("negate", 0))
    if negate not in (0, 1):
        raise MapError(f"{path}: negate must be 0 or 1, got {negate}")
    width, height, maxval, pixels = read_pgm(path.parent / str(meta["image"]))
    image_rows = []
    for r in range(height):
        row = []
        for value in pixels[r * width : (r + 1) * width]:
            p = value / maxval if negate else (maxval - value) / maxval
            row.append(FREE if p < free else OBSTACLE)
        image_rows.append("".join(row))
    corners = {}
    for key in ("start", "goal"):
        value = meta[key]
        if not (isinstance(value, list) and len(value) == 2 and all(isinstance(v, int) for v in value)):
            raise MapError(f"{path}: '{key}' must be a corner [x, y] of integers, got {value!r}")
        corners[key] = (value[0], value[1])
    tile_map = TileMap(
        name=str(meta.get("name", path.stem)),
        rows=tuple(reversed(image_rows)),
        start=corners["start"],
        goal=corners["goal"],
        description=f"map_server map {path.name}",
    )
    validate_map(tile_map, str(path))
    return tile_map


def potential(state: State, goal: State) -> float:
    """Phi(s) = 1 / distance(s, goal); +inf at the goal."""
    d = math.sqrt((goal[0] - state[0]) ** 2 + (goal[1] - state[1]) ** 2)
    return math.inf if d == 0 else 1.0 / d
