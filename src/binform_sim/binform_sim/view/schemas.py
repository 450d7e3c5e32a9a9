"""ROS 2 message definitions as Foxglove's ``ros2msg`` schema encoding expects them.

The text of a type is its .msg definition followed, for every type it depends on, by a line
of 80 ``=``, ``MSG: package/Type`` and that type's definition: the concatenation the
Foxglove ROS 2 bridge and rosbag2's MCAP storage write (and rosbags' writer, which made the
project's bags, generates), so a live channel and a recorded bag's schema are the same text.
"""

from __future__ import annotations

from functools import cache
from typing import Any

from rosbags.typesys import Stores, get_typestore

ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"


@cache
def typestore() -> Any:
    """rosbags' ROS 2 Jazzy type store (definitions and a CDR deserializer)."""
    return get_typestore(Stores.ROS2_JAZZY)


def ros2msg_definition(msgtype: str) -> str:
    """The ros2msg schema text of ``msgtype`` (e.g. ``geometry_msgs/msg/Vector3Stamped``);
    ValueError naming the type if the ROS 2 Jazzy type store does not know it."""
    store = typestore()
    if msgtype not in store.fielddefs:
        raise ValueError(f"message type {msgtype!r} is unknown to the ROS 2 Jazzy type store")
    text, _ = store.generate_msgdef(msgtype, ros_version=2)
    return str(text)
