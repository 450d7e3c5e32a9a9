"""``binform topic pub TOPIC TYPE VALUES``: publish a message, like ``ros2 topic pub``.

VALUES is YAML (a mapping of the message's fields, nested for nested messages, e.g.
``"{twist: {linear: {x: 0.1}}}"``; empty for the defaults); ``--once`` publishes one message,
``--times N`` N of them, otherwise it publishes at ``--rate`` Hz until Ctrl-C. It first waits
up to ``--timeout`` s for ``-w N`` matched subscriptions (default: 1 with --once/--times, else
0), as ros2 topic pub does. Publishing on a running binform run's topics ends that
run: every node checks that its topics have no publisher but the run's own
(docs/reference/faults.md), which is one way to test a run's fault handling by hand.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import yaml
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy

from binform_common.exit_codes import EXIT_OK
from binform_common.ros.message_types import message_class
from binform_sim.tools.echo import to_plain
from binform_sim.tools.session import POLL_S, UsageError, full_topic, guarded, ros_session

_FLOATS = ("double", "float")
_INTEGERS = (
    "octet",
    "char",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
)


def _primitive(kind: str, value: Any, path: str) -> Any:
    """``value`` as a field of ROS type ``kind`` takes it (this build of the message classes
    does not check), UsageError if it cannot be one."""
    fits = {
        "boolean": isinstance(value, bool),
        "string": isinstance(value, str),
        "wstring": isinstance(value, str),
    }.get(kind)
    if kind in _FLOATS:
        fits = isinstance(value, (int, float)) and not isinstance(value, bool)
        value = float(value) if fits else value
    elif kind in _INTEGERS:
        fits = isinstance(value, int) and not isinstance(value, bool)
    if not fits:
        raise UsageError(f"{path}: {value!r} is not a {kind}")
    return value


def _value(kind: str, value: Any, path: str) -> Any:
    """A primitive field's value, or a sequence's or array's elements each checked."""
    base = kind.removeprefix("sequence<").split("[")[0].split(",")[0].rstrip(">")
    base = base.split("<=")[0]  # a bounded string: string<=10
    if kind.startswith("sequence<") or kind.endswith("]"):
        if not isinstance(value, list):
            raise UsageError(f"{path}: give a list for a {kind}, e.g. [1.0, 2.0]")
        return [_primitive(base, v, f"{path}[{i}]") for i, v in enumerate(value)]
    return _primitive(base, value, path)


def filled(msg: Any, values: Any, where: str = "") -> Any:
    """``msg`` with the fields of the mapping ``values`` set (nested messages recursively);
    UsageError naming a field the message has not, or a value of the wrong kind."""
    if values is None:
        return msg
    if not isinstance(values, dict):
        raise UsageError(f"{where or 'VALUES'}: give a mapping of fields, e.g. '{{data: hi}}'")
    fields = msg.get_fields_and_field_types()
    for name, value in values.items():
        path = f"{where}.{name}" if where else str(name)
        if name not in fields:
            raise UsageError(
                f"{path}: {type(msg).__name__} has no field {name!r} (its fields: "
                f"{', '.join(fields)})"
            )
        current = getattr(msg, name)
        if hasattr(current, "get_fields_and_field_types"):
            setattr(msg, name, filled(current, value, path))
            continue
        checked = _value(fields[name], value, path)
        try:
            setattr(msg, name, checked)
        except (TypeError, ValueError, AssertionError) as exc:  # an array's size, a range
            raise UsageError(f"{path}: {value!r} does not fit a {fields[name]} ({exc})") from None
    return msg


def message_of(msgtype: str, text: str) -> Any:
    """A message of type ``msgtype`` ('pkg/msg/Type') with the YAML ``text``'s fields."""
    try:
        cls = message_class(msgtype)
    except ValueError:
        raise UsageError(
            f"unknown message type {msgtype!r}: give pkg/msg/Type of an installed package, "
            f"e.g. std_msgs/msg/String"
        ) from None
    try:
        values = yaml.safe_load(text) if text.strip() else None
    except yaml.YAMLError as exc:
        raise UsageError(f"VALUES is not valid YAML: {exc}") from None
    return filled(cls(), values)


@guarded
def cmd_topic_pub(args: argparse.Namespace) -> int:
    if args.rate <= 0:
        raise UsageError(f"--rate {args.rate:g}: give a positive rate in Hz")
    topic = full_topic(args.topic)
    msg = message_of(args.type, args.values)
    times = 1 if args.once else args.times
    with ros_session(args.domain_id, "topic_pub") as node:
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        publisher = node.create_publisher(type(msg), topic, qos)
        deadline = time.monotonic() + args.timeout
        wait = args.wait_matching_subscriptions
        wanted = (1 if times is not None else 0) if wait is None else wait
        while publisher.get_subscription_count() < wanted and time.monotonic() < deadline:
            time.sleep(POLL_S)
        print("publisher: beginning loop", flush=True)
        sent = 0
        while times is None or sent < times:
            publisher.publish(msg)
            sent += 1
            print(f"publishing #{sent}: {to_plain(msg)}", flush=True)
            if times is None or sent < times:
                time.sleep(1.0 / args.rate)
        if times is not None:  # let reliable subscribers have the last one
            publisher.wait_for_all_acked(timeout=Duration(nanoseconds=int(args.timeout * 1e9)))
    return EXIT_OK
