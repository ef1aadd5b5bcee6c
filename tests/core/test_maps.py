"""Map format, validation and the map_server loader."""

from __future__ import annotations

import functools
import operator
from pathlib import Path

import numpy as np
import pytest

from adrl.errors import MapError
from adrl.maps import SHIPPED, load_map, parse_map, reachable, shipped_map

GOOD = """# a tiny map
name: tiny
start: 0 0
goal: 3 2
grid:
....
.#..
"""


def test_parse_reads_rows_bottom_up():
    m = parse_map(GOOD)
    assert (m.width, m.height, m.start, m.goal) == (4, 2, (0, 0), (3, 2))
    assert m.is_obstacle(1, 0) and not m.is_obstacle(1, 1)
    assert m.is_obstacle(-1, 0) and m.is_obstacle(4, 0), "outside the map counts as obstacle"


def test_text_round_trip():
    m = parse_map(GOOD)
    again = parse_map(m.to_text())
    assert (again.rows, again.start, again.goal, again.name) == (m.rows, m.start, m.goal, m.name)


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_maps_load_and_reach_goal(name):
    m = shipped_map(name)
    assert m.goal in reachable(m, m.start)


@pytest.mark.parametrize(
    "text, message",
    [
        (GOOD.replace(".#..", ".#."), r"<string>:7: ragged grid, row has 3 tiles but the first row has 4"),
        (GOOD.replace(".#..", ".x.."), r"<string>:7, column 2: unknown grid symbol 'x'"),
        (GOOD.replace("start: 0 0", "start: 9 0"), r"start \(9, 0\) is off the map; corners run over 0 <= x <= 4"),
        (GOOD.replace("start: 0 0", "start: zero"), r"'start' must be two integers"),
        (GOOD.replace("start: 0 0\n", ""), r"missing 'start: x y'"),
        (GOOD.replace("name: tiny", "size: 3"), r"<string>:2: expected 'name:', 'start:', 'goal:' or 'grid:'"),
        ("start: 1 1\ngoal: 0 0\ngrid:\n##\n##\n", r"start \(1, 1\) is inside an obstacle"),
        ("start: 0 0\ngoal: 3 0\ngrid:\n.#.\n.#.\n", r"goal \(3, 0\) cannot be reached"),
        ("start: 0 0\ngoal: 1 1\ngrid:\n", r"no grid rows"),
    ],
)
def test_malformed_maps_are_refused_with_position(text, message):
    with pytest.raises(MapError, match=message):
        parse_map(text)


def test_missing_file_is_named(tmp_path: Path):
    with pytest.raises(MapError, match=r"map file not found: .*nope.map"):
        load_map(tmp_path / "nope.map")


def write_map_server(tmp_path: Path, pixels: list[list[int]], **meta) -> Path:
    h, w = len(pixels), len(pixels[0])
    (tmp_path / "m.pgm").write_bytes(b"P5\n# made by a test\n%d %d\n255\n" % (w, h) + bytes(functools.reduce(operator.iadd, pixels, [])))
    lines = ["image: m.pgm", "resolution: 0.05", "origin: [0.0, 0.0, 0.0]", "negate: 0",
             "occupied_thresh: 0.65", "free_thresh: 0.196"] + [f"{k}: {v}" for k, v in meta.items()]
    path = tmp_path / "m.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_map_server_map_becomes_tiles(tmp_path: Path):
    # top image row is the highest y; 0 = black = occupied, 254 = free, 205 = unknown
    path = write_map_server(tmp_path, [[254, 254, 254], [254, 0, 205], [254, 254, 254]],
                            start="[0, 0]", goal="[3, 3]")
    m = load_map(path)
    assert m.rows == ("...", ".##", "...")


def test_map_server_bad_threshold_is_named(tmp_path: Path):
    path = write_map_server(tmp_path, [[254]], start="[0, 0]", goal="[1, 1]")
    path.write_text(path.read_text().replace("free_thresh: 0.196", "free_thresh: 0.9"))
    with pytest.raises(MapError, match=r"free_thresh <= occupied_thresh"):
        load_map(path)


def test_map_server_truncated_image_is_named(tmp_path: Path):
    path = write_map_server(tmp_path, [[254, 254], [254, 254]], start="[0, 0]", goal="[2, 2]")
    (tmp_path / "m.pgm").write_bytes(b"P5\n2 2\n255\n\xfe\xfe")
    with pytest.raises(MapError, match=r"PGM has 2 pixels, header says 2 x 2 = 4"):
        load_map(path)


def test_map_server_modes_follow_map_server(tmp_path: Path):
    """Pixels 0, 100, 128, 254, 255 (maxval 255) in each mode; a tile is free exactly where map_server's
    cell value is 0 (occupied, unknown and in-between values are obstacles)."""
    expected = {
        ("trinary", 0): "###..",  # occ = 1 - p/255: free below 0.25
        ("trinary", 1): ".####",  # negate: occ = p/255
        ("scale", 0): "###..",    # the same ends; between the thresholds a value 1..99, not free
        ("raw", 0): ".####",      # the value is p itself: 0 free, 100 occupied, over 100 unknown
        ("raw", 1): ".####",      # raw ignores negate, as in map_server
    }
    (tmp_path / "m.pgm").write_bytes(b"P5\n5 1\n255\n" + bytes([0, 100, 128, 254, 255]))
    for (mode, negate), tiles in expected.items():
        corners = "start: [3, 0]\ngoal: [5, 1]" if tiles.endswith("..") else "start: [0, 0]\ngoal: [1, 1]"
        (tmp_path / "m.yaml").write_text(f"image: m.pgm\nresolution: 0.1\nmode: {mode}\nnegate: {negate}\n"
                                         f"occupied_thresh: 0.65\nfree_thresh: 0.25\n{corners}\n")
        assert load_map(tmp_path / "m.yaml").rows == (tiles,), (mode, negate)


def test_a_16_bit_pgm_reads_like_its_8_bit_twin(tmp_path: Path):
    eight = [[254, 254, 254], [254, 0, 205], [254, 254, 254]]
    path = write_map_server(tmp_path, eight, start="[0, 0]", goal="[3, 3]")
    sixteen = b"".join(int(v * 257).to_bytes(2, "big") for v in functools.reduce(operator.iadd, eight, []))
    (tmp_path / "m.pgm").write_bytes(b"P5\n# sixteen bit\n3 3\n65535\n" + sixteen)
    assert load_map(path).rows == ("...", ".##", "...")


def test_a_2000_by_2000_map_validates(tmp_path: Path):
    rows = ["." * 2000] + ["." * 1999 + "#"] * 1999
    m = parse_map("start: 0 0\ngoal: 2000 2000\ngrid:\n" + "\n".join(rows) + "\n")
    assert (m.width, m.height) == (2000, 2000)
    walled = ["." * 1000 + "##" + "." * 998] * 2000  # a wall two tiles thick, top to bottom
    with pytest.raises(MapError, match=r"goal \(2000, 2000\) cannot be reached from start \(0, 0\)"):
        parse_map("start: 0 0\ngoal: 2000 2000\ngrid:\n" + "\n".join(walled) + "\n")


def test_compiled_reachability_agrees_with_the_exact_segment_test():
    """The whole-map move masks + compiled search give the corners a search with geometry.segment_feasible
    (the cost oracle's own test) gives, on random maps with walls."""
    import random
    from collections import deque

    from adrl.geometry import segment_feasible
    from adrl.maps import ATOMIC_MOVES, TileMap

    rng = random.Random(7)
    for _ in range(60):
        width, height = rng.randint(1, 9), rng.randint(1, 9)
        rows = tuple("".join("#" if rng.random() < 0.4 else "." for _ in range(width)) for _ in range(height))
        m = TileMap("r", rows, (0, 0), (width, height))
        free = [(x, y) for x in range(width + 1) for y in range(height + 1)
                if not all(m.is_obstacle(c, r) for c in (x - 1, x) for r in (y - 1, y))]
        if not free:
            continue
        start = rng.choice(free)
        seen, frontier = {start}, deque([start])
        while frontier:
            x, y = frontier.popleft()
            for dx, dy in ATOMIC_MOVES:
                nxt = (x + dx, y + dy)
                if nxt not in seen and segment_feasible(m, (x, y), nxt):
                    seen.add(nxt)
                    frontier.append(nxt)
        assert reachable(m, start) == seen, rows


def test_a_map_saver_png_at_half_metre_tiles(tmp_path: Path):
    """A 400 x 300-cell trinary PNG as map_saver writes it (254 free, 0 occupied, 205 unknown, 0.05 m) at
    tile_size 0.5: 40 x 30 tiles, an obstacle wherever a 10 x 10 block holds an occupied or unknown cell."""
    from PIL import Image

    from adrl.cli import main

    cells = np.full((300, 400), 205, dtype=np.uint8)
    cells[5:295, 5:395] = 254          # free inside a 5-cell unknown border: the border tiles are obstacles
    cells[100:103, 0:250] = 0          # a wall 3 cells thick in image rows 100-102 (tile row 10 from the top)
    Image.fromarray(cells, mode="L").save(tmp_path / "room.png")
    (tmp_path / "room.yaml").write_text("image: room.png\nmode: trinary\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"
                                        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\ntile_size: 0.5\n"
                                        "start_xy: [1.0, 1.0]\ngoal_xy: [19.0, 14.0]\n")
    m = load_map(tmp_path / "room.yaml")
    assert (m.width, m.height, m.start, m.goal) == (40, 30, (2, 2), (38, 28))
    border = 2 * 40 + 2 * 28
    wall = 25 - 1  # tiles 0-24 of tile row 19 from the bottom, less the border tile 0 already counted
    assert sum(row.count("#") for row in m.rows) == border + wall
    assert m.rows[19] == "#" * 25 + "." * 14 + "#"
    assert main(["map", str(tmp_path / "room.yaml"), "--draw", str(tmp_path / "room_tiles.png")]) == 0
    assert Image.open(tmp_path / "room_tiles.png").size[0] > 300


def test_tile_size_must_be_a_multiple_of_the_resolution(tmp_path: Path):
    path = write_map_server(tmp_path, [[254] * 4] * 4, start="[0, 0]", goal="[1, 1]")
    path.write_text(path.read_text() + "tile_size: 0.07\n")
    with pytest.raises(MapError, match=r"'tile_size' 0.07 m must be a whole multiple of the resolution 0.05 m"):
        load_map(path)
