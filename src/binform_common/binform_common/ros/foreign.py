"""What a host can say of foreign traffic on a run's topics: the values of a message that
is not the run's, and the publishers of another type than the run's on the live graph.

DDS matches a subscription only with writers of its own type, so a publisher of another
type (``binform topic pub /agent_1/cmd_vel std_msgs/msg/String ...``) is never counted
among a subscription's publishers; the graph lists it, by name and type, all the same.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from rclpy.node import Node
from rclpy.serialization import deserialize_message

TEXT_MAX = 240  # characters of a message's values in an error line


def type_name(msg_type: Any) -> str:
    """``geometry_msgs/msg/TwistStamped`` for the class of that message."""
    return f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"


def _leaves(message: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(dotted name, value) of every field of a message; a stamp as one, in seconds."""
    for name, kind in message.get_fields_and_field_types().items():
        value = getattr(message, name)
        if kind == "builtin_interfaces/Time":
            yield prefix + name, Seconds(f"{value.sec}.{value.nanosec:09d} s")
        elif hasattr(value, "get_fields_and_field_types"):
            yield from _leaves(value, f"{prefix}{name}.")
        else:
            yield prefix + name, value


class Seconds(str):
    """A stamp's text: shown as it is, not quoted."""


def _value(value: Any) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:g}"
    if isinstance(value, Seconds):
        return str(value)
    if isinstance(value, str):
        return repr(value)
    if hasattr(value, "__len__") and not isinstance(value, bytes):
        return (
            "["
            + ", ".join(_value(v) for v in list(value)[:6])
            + (", ..." if len(value) > 6 else "")
            + "]"
        )
    return str(value)


def message_text(data: bytes, msg_type: Any) -> str:
    """A message's fields and values in one line (``twist.linear.x = nan, ...``), cut at
    TEXT_MAX characters; or why it cannot be read as ``msg_type``."""
    try:
        message = deserialize_message(data, msg_type)
    except Exception:  # not CDR of that type: its size alone says something
        return f"not a {type_name(msg_type)}"
    text = ", ".join(f"{name} = {_value(value)}" for name, value in _leaves(message))
    return text if len(text) <= TEXT_MAX else text[: TEXT_MAX - 3] + "..."


def _publisher(info: Any) -> str:
    node = (
        "a participant discovery has not named yet"
        if info.node_name == "_NODE_NAME_UNKNOWN_"
        else f"{info.node_namespace.rstrip('/')}/{info.node_name}"
    )
    gid = ".".join(f"{b:02x}" for b in info.endpoint_gid)
    return f"{node} ({info.topic_type}, gid {gid})"


class OtherTypes:
    """:func:`wrong_type_publishers` as often as asked, but at most MAX_SHARE of the time:
    the graph's topics cost about 9 ms per call at 600 topics (N = 100 in one container,
    under load), so at N = 1,000 a look every 0.5 s would take a fifth of a core; it is
    then made every few seconds instead."""

    MAX_SHARE = 0.02
    UNNAMED_S = 2.0  # how long a publisher whose node discovery has not named is given

    def __init__(self) -> None:
        self._next = 0.0
        self._unnamed_since: dict[bytes, float] = {}

    def __call__(self, nodes: Sequence[Node]) -> list[str]:
        started = time.monotonic()
        if started < self._next:
            return []
        found = wrong_type_publishers(nodes, self._named)
        self._next = started + (time.monotonic() - started) / self.MAX_SHARE
        return found

    def _named(self, info: Any) -> bool:
        """Whether to report ``info`` now: its node is named, or discovery has had
        UNNAMED_S to name it (the endpoint is often discovered before its node's name)."""
        if info.node_name != "_NODE_NAME_UNKNOWN_":
            return True
        first = self._unnamed_since.setdefault(bytes(info.endpoint_gid), time.monotonic())
        return time.monotonic() - first >= self.UNNAMED_S


def wrong_type_publishers(
    nodes: Sequence[Node], report_now: Callable[[Any], bool] = lambda info: True
) -> list[str]:
    """For each topic that ``nodes`` (one process's) subscribe to: its publishers of another
    type than the subscription's (those ``report_now`` lets through), named with their types
    and GIDs. One look at the graph's topics and types for the whole process; the publishers
    are asked for only of a topic that has more than one type."""
    if not nodes:
        return []
    types = dict(nodes[0].get_topic_names_and_types())
    found: list[str] = []
    looked: set[str] = set()
    for node in nodes:
        for sub in node.subscriptions:
            topic = sub.topic_name
            if topic in looked or len(types.get(topic, ())) < 2:
                continue
            looked.add(topic)
            expected = type_name(sub.msg_type)
            wrong = [
                info
                for info in node.get_publishers_info_by_topic(topic)
                if info.topic_type != expected and report_now(info)
            ]
            if wrong:
                found.append(
                    f"{len(wrong)} publisher(s) of another type than the run's {expected} on "
                    f"{topic}: {', '.join(map(_publisher, wrong))}"
                )
    return found
