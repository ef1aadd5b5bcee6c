"""QoS profiles of the adrl topics."""

from __future__ import annotations

from adrl.names import STEP_QUEUE_DEPTH
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STEP = QoSProfile(depth=STEP_QUEUE_DEPTH, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL)
"""Lockstep traffic: reliable and keep-all, so a reader that falls behind (the recorder on a
busy machine) still gets every message; with keep-last a writer would overwrite samples the
slow reader had not acknowledged yet."""
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""The map: late joiners (viewers, recorders) still get it."""
