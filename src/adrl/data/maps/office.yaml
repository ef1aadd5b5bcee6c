# A robot map as ROS 2's map_saver writes it (examples/robot_map.py draws the same): a walled room of
# 20 x 15 m with two inner walls, at 0.05 m a cell, coarse-grained into 0.5 m tiles.
name: office
image: office.png
mode: trinary
resolution: 0.05
origin: [-2.0, -1.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
# adrl's keys: tiles of 0.5 m, start and goal in metres (map frame)
tile_size: 0.5
start_xy: [-0.5, 0.0]
goal_xy: [16.5, 12.0]
