"""Which node a stalled run waited on, from the nodes' ``stall`` reports (ROS-free).

A node that makes no progress for a second reports ``stall`` with the topics it lacks
(binform_common.ros.host, binform_common.reports; its log says the same in words). When one
node stops answering (paused, swapped out, on a slow host), every node downstream of it
stalls too, but it does not wait itself: the one to name is the node that others wait on
and that is not waiting itself. A node whose process did not run (SIGSTOP, starved of CPU)
reports ``not_running`` when it runs again instead of a wait.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping

from binform_common import topics
from binform_sim.run.plan import RECORDER


def awaited(waited_for: Collection[str], publisher_of: Mapping[str, str]) -> set[str]:
    """The nodes a ``stall`` report's topics name: their publishers (and the recorder, whose
    progress topic the plant's flow control waits on)."""
    nodes = {publisher_of[t] for t in waited_for if t in publisher_of}
    return nodes | ({RECORDER} if topics.RECORDED in waited_for else set())


def stall_causes(waits: Mapping[str, Iterable[str]]) -> list[str]:
    """``waits``: waiting node -> nodes it waited on. The nodes waited on that were not
    waiting themselves (the start of the chain); all waited-on nodes if every one waited."""
    waited_on = {node for targets in waits.values() for node in targets}
    quiet = waited_on - set(waits)
    return sorted(quiet or waited_on)
