"""Make rclpy usable without sourcing anything: set what a ROS setup script would."""

from __future__ import annotations

import os
import sys
from pathlib import Path


def ensure_ros_environment() -> None:
    """Set AMENT_PREFIX_PATH to the running venv when unset (ament_index lookups need it)."""
    os.environ.setdefault("AMENT_PREFIX_PATH", str(Path(sys.prefix)))
