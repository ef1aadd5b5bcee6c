"""Run logs: MCAP files in rosbag2's layout, written and read without ROS."""
