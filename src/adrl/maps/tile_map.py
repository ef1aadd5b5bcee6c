"""TileMap: the grid of free and obstacle tiles with a start and a goal corner."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..geometry import State

FREE, OBSTACLE = ".", "#"
ATOMIC_MOVES: tuple[tuple[int, int], ...] = tuple(
    (dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)
)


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
    frame: tuple[float, float, float] = field(default=(1.0, 0.0, 0.0), compare=False)
    """Where the tiles sit in metres: (metres per tile, origin x, origin y) of tile corner (0, 0). A text map's
    tile is 1 unit at the origin; a map_server map's is its ``tile_size`` at its ``origin`` (the continuous
    worlds, adrl/continuous/plane.py, place their obstacles in metres by it)."""
    _flat: bytes = field(init=False, repr=False, compare=False)
    """One byte per tile, row-major from the bottom row: 1 obstacle, 0 free (fast to index, 1 B a tile)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "_flat", "".join(self.rows).encode("ascii").translate(_TO_BITS))

    @property
    def width(self) -> int:
        return len(self.rows[0])

    @property
    def height(self) -> int:
        return len(self.rows)

    def is_obstacle(self, col: int, row: int) -> bool:
        """True for obstacle tiles and for every tile outside the map."""
        width = len(self.rows[0])
        if not (0 <= col < width and 0 <= row < len(self.rows)):
            return True
        return self._flat[row * width + col] == 1

    def obstacle_grid(self) -> np.ndarray:
        """The obstacles as a bool array indexed [row, col] (row 0 at the bottom)."""
        return np.frombuffer(self._flat, dtype=np.uint8).reshape(self.height, self.width).astype(np.bool_)

    def to_text(self) -> str:
        """The map in the text format (``parse_map`` reads it back unchanged)."""
        lines = [f"# {line}" for line in self.description.splitlines()]
        lines += [f"name: {self.name}", f"start: {self.start[0]} {self.start[1]}",
                  f"goal: {self.goal[0]} {self.goal[1]}", "grid:"]
        lines += list(reversed(self.rows))
        return "\n".join(lines) + "\n"


_TO_BITS = bytes.maketrans(b".#", b"\x00\x01")


def potential(state: tuple[float, float], goal: tuple[float, float]) -> float:
    """Phi(s) = 1 / distance(s, goal); +inf at the goal (a corner's, or a continuous point's: adrl/continuous/)."""
    d = math.sqrt((goal[0] - state[0]) ** 2 + (goal[1] - state[1]) ** 2)
    return math.inf if d == 0 else 1.0 / d
