"""Run logs: MCAP files in rosbag2's layout, written and read without ROS.

Each module is public API; ``__all__`` names them."""

__all__ = [
    "in_process", "live", "reader", "recorder", "rerun", "rosbag2", "sinks"
]
