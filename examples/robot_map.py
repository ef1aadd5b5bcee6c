#!/usr/bin/env python3
"""Load a robot map: a PNG as ROS 2's map_saver writes it, coarse-grained into adrl tiles.

What it shows: a 400 x 300-cell occupancy image at 0.05 m per cell (trinary: 254 free,
0 occupied, 205 unknown), with a map_server YAML that adds adrl's keys: `tile_size: 0.5`
groups 10 x 10 cells into one tile (a tile is an obstacle when any of its cells is
occupied or unknown), and the start and goal are given in metres in the map frame. It
prints the tile map's size and headroom and draws it.

Run: .venv/bin/python examples/robot_map.py [--out FOLDER]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from adrl.experiments.figures import plot_map
from adrl.maps import load_map

YAML = """image: office.png
mode: trinary
resolution: 0.05
origin: [-2.0, -1.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
# adrl's keys: tiles of 0.5 m, start and goal in metres (map frame)
tile_size: 0.5
start_xy: [-1.0, -0.5]
goal_xy: [16.5, 12.0]
"""


def office_image() -> np.ndarray:
    """400 x 300 cells: unknown outside, a walled room with two inner walls and a doorway in each."""
    cells = np.full((300, 400), 205, dtype=np.uint8)        # unknown
    cells[10:290, 10:390] = 254                               # free inside the room
    cells[10:290, 10:14] = cells[10:290, 386:390] = 0         # outer walls (0.2 m thick)
    cells[10:14, 10:390] = cells[286:290, 10:390] = 0
    cells[10:200, 150:154] = 0                                # an inner wall from the top, open below
    cells[100:290, 260:264] = 0                               # another from the bottom, open above
    return cells


def write_map(folder: Path) -> Path:
    Image.fromarray(office_image(), mode="L").save(folder / "office.png")
    (folder / "office.yaml").write_text(YAML)
    return folder / "office.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="folder for the map files and the drawing (default: a temporary one)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.out or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        tile_map = load_map(write_map(folder))
        obstacles = sum(row.count("#") for row in tile_map.rows)
        print(f"{tile_map.description}: {tile_map.width} x {tile_map.height} = {tile_map.width * tile_map.height} "
              f"tiles, {obstacles} obstacles, start {tile_map.start}, goal {tile_map.goal}")
        print(f"drawn: {plot_map(tile_map, {}, folder / 'office.png.tiles.png')}")


if __name__ == "__main__":
    main()
