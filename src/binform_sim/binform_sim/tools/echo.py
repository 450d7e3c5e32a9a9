"""``binform topic echo`` and ``binform topic hz``: a subscription whose QoS adapts to the
publishers (as ``ros2 topic echo`` does), messages as YAML or CSV, and the rate statistics of
``ros2 topic hz``."""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from binform_common.exit_codes import EXIT_OK
from binform_common.ros.message_types import message_class
from binform_sim.tools.session import (
    POLL_S,
    InspectError,
    UsageError,
    alone,
    endpoint_key,
    full_topic,
    guarded,
    nothing_found,
    ros_session,
    settled,
)

ECHO_DEPTH = 100


def adapted_qos(publishers: Sequence[Any], depth: int) -> QoSProfile:
    """What ``ros2 topic echo`` asks for: reliable (transient local) only if every publisher
    offers it, else best effort (volatile); a warning when the publishers disagree."""

    reliable = sum(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
    latched = sum(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
    n = len(publishers)
    if 0 < reliable < n:
        print(
            "warning: some, but not all, publishers offer RELIABLE reliability; falling "
            "back to BEST_EFFORT: messages may be lost",
            file=sys.stderr,
        )
    if 0 < latched < n:
        print(
            "warning: some, but not all, publishers offer TRANSIENT_LOCAL durability; "
            "falling back to VOLATILE: latched messages may be missed",
            file=sys.stderr,
        )
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=(
            ReliabilityPolicy.RELIABLE if n and reliable == n else ReliabilityPolicy.BEST_EFFORT
        ),
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL if n and latched == n else DurabilityPolicy.VOLATILE
        ),
    )


def wait_for_publishers(
    node: Node, topic: str, timeout: float, settle: float, empty_after: float
) -> list[Any]:
    """The publishers of ``topic`` once at least one is discovered (and the set settled a
    little); InspectError after ``timeout``, or ``empty_after`` on an empty domain."""
    found = settled(
        lambda: sorted(node.get_publishers_info_by_topic(topic), key=endpoint_key),
        timeout,
        min(settle, 0.3),
        empty=(lambda: alone(node), empty_after),
    )
    if not found:
        raise nothing_found(f"no publisher of {topic} discovered", timeout, node, empty_after)
    return found


def resolve_type(topic: str, publishers: Sequence[Any], given: str | None) -> type:
    """The message class: the given type, else the one type the publishers agree on."""

    types = sorted({p.topic_type for p in publishers})
    if given is None and len(types) != 1:
        raise InspectError(
            f"{topic} is published with {len(types)} types ({', '.join(types)}); "
            f"name the one to use: binform topic echo {topic} TYPE"
        )
    msgtype = given or types[0]
    try:
        return message_class(msgtype)
    except ValueError:
        raise InspectError(
            f"message type {msgtype!r} of {topic} is not installed in this "
            f"Python environment; install its message package"
        ) from None


def to_plain(value: Any) -> Any:
    """A message as nested dicts/lists of Python scalars, fields in definition order."""
    if hasattr(value, "get_fields_and_field_types"):
        return {name: to_plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
    if hasattr(value, "tolist"):  # numpy arrays and scalars, array.array
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    if isinstance(value, bytes):
        return list(value)
    return value


def message_yaml(msg: Any) -> str:
    """``ros2 topic echo``'s block YAML of one message (without the ``---``)."""

    text: str = yaml.safe_dump(
        to_plain(msg), sort_keys=False, default_flow_style=False, allow_unicode=True, width=math.inf
    )
    return text


def flatten(value: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """(dotted.name[index], scalar) pairs of a plain message, in field order."""
    if isinstance(value, dict):
        return [
            pair
            for key, v in value.items()
            for pair in flatten(v, f"{prefix}.{key}" if prefix else key)
        ]
    if isinstance(value, list):
        return [pair for i, v in enumerate(value) for pair in flatten(v, f"{prefix}[{i}]")]
    return [(prefix, value)]


def _csv_cell(value: Any) -> Any:
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else value


class EchoPrinter:
    """Prints each message as YAML + ``---``, or as a CSV row after a header line."""

    def __init__(self, as_csv: bool) -> None:
        self.as_csv = as_csv
        self.count = 0
        self._csv = csv.writer(sys.stdout, lineterminator="\n")

    def __call__(self, msg: Any) -> None:
        if self.as_csv:
            pairs = flatten(to_plain(msg))
            if self.count == 0:
                self._csv.writerow(name for name, _ in pairs)
            self._csv.writerow(_csv_cell(v) for _, v in pairs)
        else:
            sys.stdout.write(message_yaml(msg) + "---\n")
        sys.stdout.flush()
        self.count += 1


@guarded
def cmd_topic_echo(args: argparse.Namespace) -> int:
    topic = full_topic(args.topic)
    count = 1 if args.once else args.count
    if count is not None and count < 1:
        raise UsageError(f"--count {count}: give at least 1")
    with ros_session(args.domain_id, "topic_echo") as node:
        publishers = wait_for_publishers(node, topic, args.timeout, args.settle, args.empty_after)
        msg_class = resolve_type(topic, publishers, args.type)
        printer = EchoPrinter(args.csv)
        node.create_subscription(msg_class, topic, printer, adapted_qos(publishers, ECHO_DEPTH))
        spin_until(node, lambda: count is not None and printer.count >= count)
    return EXIT_OK


def spin_until(
    node: Node,
    done: Callable[[], bool],
    duration: float | None = None,
    tick: Callable[[], None] = lambda: None,
) -> None:
    """Spin ``node`` on its own executor until ``done()`` or ``duration`` s have passed,
    calling ``tick()`` after every wake-up."""

    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    started = time.monotonic()
    try:
        while not done() and (duration is None or time.monotonic() - started < duration):
            executor.spin_once(timeout_sec=POLL_S)
            tick()
    finally:
        executor.shutdown(timeout_sec=0)


class RateMeter:
    """Receive times (monotonic) of the last ``window`` + 1 messages; ros2 topic hz's stats."""

    def __init__(self, window: int) -> None:
        self.times: deque[int] = deque(maxlen=window + 1)
        self.total = 0

    def __call__(self, _msg: object) -> None:
        self.times.append(time.monotonic_ns())
        self.total += 1

    def stats(self) -> tuple[float, float, float, float, int] | None:
        """(rate, min, max, std dev of the period, window) or None below 2 messages."""
        if len(self.times) < 2:
            return None
        stamps = list(self.times)
        periods = [(b - a) * 1e-9 for a, b in zip(stamps, stamps[1:])]
        mean = sum(periods) / len(periods)
        std = math.sqrt(sum((p - mean) ** 2 for p in periods) / len(periods))
        return (1.0 / mean if mean > 0 else math.inf, min(periods), max(periods), std, len(periods))


def format_rate(stats: tuple[float, float, float, float, int]) -> str:
    rate, low, high, std, window = stats
    return (
        f"average rate: {rate:.3f}\n\tmin: {low:.3f}s max: {high:.3f}s "
        f"std dev: {std:.5f}s window: {window}"
    )


@guarded
def cmd_topic_hz(args: argparse.Namespace) -> int:
    topic = full_topic(args.topic)
    if args.window < 1:
        raise UsageError(f"--window {args.window}: give at least 1 period")
    if args.duration is not None and args.duration <= 0:
        raise UsageError(f"--duration {args.duration:g}: give a positive number of seconds")
    with ros_session(args.domain_id, "topic_hz") as node:
        publishers = wait_for_publishers(node, topic, args.timeout, args.settle, args.empty_after)
        msg_class = resolve_type(topic, publishers, args.type)
        meter = RateMeter(args.window)
        node.create_subscription(
            msg_class, topic, meter, adapted_qos(publishers, ECHO_DEPTH), raw=True
        )
        progress = {"at": time.monotonic(), "printed": 0}

        def report() -> None:
            if time.monotonic() - progress["at"] < args.period:
                return
            progress["at"] = time.monotonic()
            stats = meter.stats()
            if meter.total == progress["printed"]:
                print("no new messages", flush=True)
            elif stats is not None:
                print(format_rate(stats), flush=True)
            progress["printed"] = meter.total

        spin_until(node, lambda: False, args.duration, report)
    stats = meter.stats()
    if stats is None:
        raise InspectError(
            f"{meter.total} message(s) on {topic} in {args.duration:g} s: "
            f"no rate (is the run stepping?)"
        )
    print(format_rate(stats), flush=True)
    return EXIT_OK
