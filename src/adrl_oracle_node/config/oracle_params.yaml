# Parameters of the cost-oracle node (ros2 param file format).
adrl_oracle:
  ros__parameters:
    # A shipped map (g1, g2, box9) or a path to a .map / map_server .yaml file.
    map: g1
