"""Which node a stalled run waited on, from the nodes' ``stall:`` log lines (ROS-free).

A node that makes no progress for a second logs ``stall: no progress for 1 s, waiting for
...`` naming the topics it lacks (binform_common.ros.host). When one node stops
answering (paused, swapped out, on a slow host), every node downstream of it stalls too, but
it does not wait itself: the one to name is the node that others wait on and that is not
waiting itself. A node whose process did not run (SIGSTOP, starved of CPU) says so when it
runs again (``stall: this process did not run for X s``) instead of logging a wait.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping

from binform_common.stall_log import STALL_NOT_RUNNING, STALL_RESUMED, STALL_STARTED
from binform_sim.run.plan import RECORDER

_TOPIC = re.compile(r"/[A-Za-z_][\w/]*")


def awaited(line: str, publisher_of: Mapping[str, str]) -> set[str]:
    """The nodes a ``stall: no progress ...`` line waits on: the publishers of the topics
    it names (and the recorder, for the plant's flow control); empty for other lines."""
    if STALL_STARTED not in line:
        return set()
    text = line.split(STALL_STARTED, 1)[1]
    nodes = {publisher_of[t] for t in _TOPIC.findall(text) if t in publisher_of}
    if "the recorder" in text:
        nodes.add(RECORDER)
    return nodes


def stall_causes(waits: Mapping[str, Iterable[str]]) -> list[str]:
    """``waits``: waiting node -> nodes it waited on. The nodes waited on that were not
    waiting themselves (the start of the chain); all waited-on nodes if every one waited."""
    waited_on = {node for targets in waits.values() for node in targets}
    quiet = waited_on - set(waits)
    return sorted(quiet or waited_on)


def stall_seconds(line: str) -> float | None:
    """How long a stall lasted, from a node's ``stall: resumed after X s`` log line."""
    if STALL_RESUMED not in line:
        return None
    return float(line.rsplit(STALL_RESUMED, 1)[1].split()[0])


def not_running_seconds(line: str) -> float | None:
    """How long a process did not run, from its ``stall: this process did not run for X s``."""
    if STALL_NOT_RUNNING not in line:
        return None
    return float(line.rsplit(STALL_NOT_RUNNING, 1)[1].split()[0])
