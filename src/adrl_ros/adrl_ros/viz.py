"""Viewer messages: the map as an OccupancyGrid and a path as a MarkerArray, in frame 'map'."""

from __future__ import annotations

from typing import Sequence

from geometry_msgs.msg import Point
from nav_msgs.msg import OccupancyGrid
from visualization_msgs.msg import Marker, MarkerArray

from adrl.geometry import State
from adrl.maps import TileMap
from adrl.names import MAP_FRAME


def occupancy_grid(tile_map: TileMap) -> OccupancyGrid:
    """One cell per tile, 1 m resolution, origin at corner (0, 0); 100 = obstacle, 0 = free."""
    grid = OccupancyGrid()
    grid.header.frame_id = MAP_FRAME
    grid.info.resolution = 1.0
    grid.info.width = tile_map.width
    grid.info.height = tile_map.height
    grid.data = [100 if ch == "#" else 0 for row in tile_map.rows for ch in row]
    return grid


def path_markers(states: Sequence[State], episode: int) -> MarkerArray:
    """A line strip through the visited corners."""
    marker = Marker(ns="adrl_path", id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    marker.header.frame_id = MAP_FRAME
    marker.scale.x = 0.1
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = 0.1, 0.4, 0.9, 1.0
    marker.pose.orientation.w = 1.0
    marker.points = [Point(x=float(x), y=float(y), z=0.05) for x, y in states]
    marker.text = f"episode {episode}"
    return MarkerArray(markers=[marker])
