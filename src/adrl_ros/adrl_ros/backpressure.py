"""Publishing on keep-all reliable topics when a reader falls behind: wait for it, never crash.

A reliable keep-all writer keeps every sample until each matched reader has
acknowledged it (that is how a slow recorder loses nothing); when a reader falls
1000 samples behind (adrl.names.STEP_QUEUE_DEPTH), Fast DDS blocks the write for
its maximum blocking time and then refuses it ("cannot publish data"). The
environment then waits for the reader, publishing again, so a slow viewer slows
the run down instead of ending it; a stop request ends the wait.
"""

from __future__ import annotations

import time
from typing import Any

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

from .lifecycle import StopRequest


def publish_patiently(publisher: Any, raw: bytes, stop: StopRequest | None, log: Any) -> bool:
    """Publish ``raw``, waiting while a reader is too far behind; False when a stop came first."""
    stalled_since = None
    while True:
        try:
            publisher.publish(raw)
            if stalled_since is not None:
                log.info(f"{publisher.topic_name}: readers caught up after {time.monotonic() - stalled_since:.1f} s")
            return True
        except _rclpy.RCLError as err:
            if stalled_since is None:
                stalled_since = time.monotonic()
                log.warning(f"{publisher.topic_name}: a reader is too far behind ({str(err).split(',')[0]}); "
                            "waiting for it")
            if stop is not None and stop.requested:
                return False
            time.sleep(0.01)
