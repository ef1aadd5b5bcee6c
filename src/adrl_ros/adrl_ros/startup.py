"""Node start-up shared by the adrl nodes: a bad configuration is one line and exit code 2."""

from __future__ import annotations

from typing import Callable, TypeVar

import rclpy

from adrl.errors import AdrlError

T = TypeVar("T")


def create_or_exit(node_name: str, factory: Callable[[], T]) -> T:
    """Build the node; on a configuration error print it (no traceback) and exit with status 2."""
    try:
        return factory()
    except AdrlError as err:
        print(f"{node_name}: error: {err}", flush=True)
        rclpy.try_shutdown()
        raise SystemExit(2) from err
