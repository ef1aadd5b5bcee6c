"""ROS 2 adapters shared by the adrl nodes; the learning itself lives in the ROS-free ``adrl`` core."""
