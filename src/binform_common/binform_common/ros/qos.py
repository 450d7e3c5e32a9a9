"""The QoS of every binform topic.

Step topics are reliable and volatile with KEEP_ALL history: in lockstep at most one sample
per topic is in flight between loop nodes, and the recorder (outside the loop) must never
lose one; the plant sim bounds how far it runs ahead of the recorder. Realtime mode keeps the
latest samples instead (nothing waits for a message there).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STEP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=64,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# Every node announces itself once, and all of them may do so before the plant sim reads any:
# a keep-last reader history (one instance: String has no key) would drop the oldest.
READY_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# Realtime topics keep the last samples: a writer never blocks on a slow or dead reader
# (KEEP_ALL would, once its history filled), and a loop node only needs the latest.
REALTIME_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1000,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
