"""The QoS profiles of the node's endpoints that differ from rclpy's defaults."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

MAKE_PLAN_QUEUE = 100  # make_plan requests DDS keeps until an executor thread takes them

LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# A deep request queue: the default service QoS keeps 10 requests, and a burst of more
# calls than that arriving between two executor wake-ups would lose the oldest, whose
# callers would wait forever; the scheduler answers those beyond its own queue at once.
SERVICE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=MAKE_PLAN_QUEUE,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
