"""Message classes by ROS type name ("pkg/msg/Type"), without rosidl_runtime_py."""

from __future__ import annotations

import importlib


def message_class(msgtype: str) -> type:
    """The rclpy message class of e.g. 'geometry_msgs/msg/Vector3Stamped'."""
    try:
        package, kind, name = msgtype.split("/")
        found: type = getattr(importlib.import_module(f"{package}.{kind}"), name)
        return found
    except (ValueError, ImportError, AttributeError) as exc:
        raise ValueError(f"unknown message type {msgtype!r}") from exc
