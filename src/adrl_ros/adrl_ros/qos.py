"""QoS profiles of the adrl topics."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from adrl.names import STEP_QUEUE_DEPTH, RecordedTopic

STEP = QoSProfile(depth=STEP_QUEUE_DEPTH, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL)
"""Lockstep traffic: reliable and keep-all, so a reader that falls behind (the recorder on a
busy machine) still gets every message; with keep-last a writer would overwrite samples the
slow reader had not acknowledged yet."""
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""The map, the run's end: late joiners (viewers, recorders, an oracle) still get it."""


def profile_of(topic: RecordedTopic) -> QoSProfile:
    """The QoS a recorded topic's publishers offer (adrl.names.RECORDED_TOPICS), for subscribing or publishing."""
    return QoSProfile(depth=topic.depth, reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_ALL if topic.history == "keep_all" else HistoryPolicy.KEEP_LAST,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if topic.durability == "transient_local"
                      else DurabilityPolicy.VOLATILE)
