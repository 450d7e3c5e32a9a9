"""``binform topic ...`` and ``binform node ...``: the ros2 CLI's graph tools on rclpy alone.

The PyPI rclpy ships no ros2 command line, so these rebuild ``ros2 topic list/echo/hz/info``
and ``ros2 node list/info`` on rclpy's graph API. There is no daemon: each command starts a
node, waits until discovery has settled (the answer stopped changing for ``--settle`` s)
or ``--timeout`` s have passed, answers and exits. Unless the environment says otherwise the
commands discover the way ``binform run`` does (localhost only, UDPv4); ROS_DOMAIN_ID
comes from the environment or ``--domain-id``.

Exit codes: 0 success, 1 nothing to inspect (nothing discovered in time), 2 invalid
arguments, 130 interrupted (Ctrl-C, no traceback).
"""

from __future__ import annotations

import argparse
import csv
import faulthandler
import math
import os
import signal
import sys
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, TypeVar

import rclpy
import yaml
from rclpy.context import Context
from rclpy.exceptions import InvalidTopicNameException
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node, NodeNameNonExistentError
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.validate_full_topic_name import validate_full_topic_name
from rclpy.validate_namespace import validate_namespace
from rclpy.validate_node_name import validate_node_name

from binform_common.exit_codes import EXIT_FAILED, EXIT_INVALID, EXIT_OK
from binform_common.ros.message_types import message_class

UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"  # rmw's name for an endpoint whose node is not known yet
DEFAULT_TIMEOUT_S = 10.0
DEFAULT_SETTLE_S = 2.0
POLL_S = 0.1
STOP_S = 20.0  # from Ctrl-C to the end of a command, teardown included
ECHO_DEPTH = 100
T = TypeVar("T")


class InspectError(RuntimeError):
    """Nothing to inspect: exit 1 with a message that says what is missing and what to try."""


class UsageError(ValueError):
    """Invalid arguments found after parsing: exit 2."""


def guarded(func: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Errors to stderr with the exit code of their kind (1 nothing found, 2 bad arguments)."""

    def run(args: argparse.Namespace) -> int:
        previous = signal.signal(signal.SIGINT, _interrupted)
        try:
            return func(args)
        except UsageError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_INVALID
        except InspectError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_FAILED
        except BrokenPipeError:  # `binform topic echo ... | head`: stop quietly
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return EXIT_OK
        finally:
            signal.signal(signal.SIGINT, previous)

    return run


def _interrupted(signum: int, frame: Any) -> None:
    """Ctrl-C: KeyboardInterrupt, as by default, and a deadline: a command that has not
    ended STOP_S later (stuck in the middleware) prints every thread's stack and exits 1."""
    faulthandler.dump_traceback_later(STOP_S, exit=True)
    raise KeyboardInterrupt


# -- ROS session -------------------------------------------------------------------------
def discovery_defaults() -> None:
    """Discover like ``binform run`` (localhost, UDPv4) unless the environment says otherwise."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")


def domain_of(domain_id: int | None) -> int:
    """The ROS_DOMAIN_ID a command uses: ``--domain-id`` or the environment (default 0)."""
    if domain_id is not None:
        return domain_id
    try:
        return int(os.environ.get("ROS_DOMAIN_ID", "0") or 0)
    except ValueError:
        raise UsageError(
            f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']!r} is not a number; "
            f"set it to 0..232 or pass --domain-id"
        ) from None


TEARDOWN_S = 10.0
TOOL_PREFIX = "_binform_"  # the hidden node of every inspection tool


@contextmanager
def ros_session(domain_id: int | None, role: str) -> Iterator[Node]:
    """A private rclpy context and one hidden node (no rosout, no parameter or type
    description services); torn down however the block ends."""
    discovery_defaults()
    domain = domain_of(domain_id)
    if not 0 <= domain <= 232:
        raise UsageError(f"ROS domain {domain} is outside 0..232")
    os.environ["ROS_DOMAIN_ID"] = str(domain)  # what rcl reads, and what errors name

    context = Context()
    rclpy.init(context=context, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = Node(
            f"{TOOL_PREFIX}{role}_{os.getpid()}",
            context=context,
            enable_rosout=False,
            start_parameter_services=False,
            parameter_overrides=[Parameter("start_type_description_service", value=False)],
        )
        yield node
    finally:
        # rclpy's teardown has been seen to spin forever (holding the GIL) in
        # destroy_when_not_in_use; faulthandler's C watchdog ends the process then.
        faulthandler.dump_traceback_later(TEARDOWN_S, exit=True)
        if node is not None:
            node.destroy_node()
        context.try_shutdown()
        faulthandler.cancel_dump_traceback_later()


def settled(
    fetch: Callable[[], T],
    timeout: float,
    settle: float,
    ready: Callable[[T], bool] = bool,
    empty: tuple[Callable[[], bool], float] | None = None,
) -> T | None:
    """Poll ``fetch()`` until it is ``ready`` and unchanged for ``settle`` s. At ``timeout``:
    the last ready answer (discovery may still be trickling in), or None if none was. With
    ``empty = (alone, after)``: None as soon as ``after`` s passed and ``alone()`` (nothing
    else on the domain at all), instead of waiting the whole ``timeout``."""
    start = time.monotonic()
    deadline = start + timeout
    last: T | None = None
    since = start
    while True:
        now = time.monotonic()
        value = fetch()
        if not ready(value):
            last = None
        elif value != last:
            last, since = value, now
        elif now - since >= settle:
            return value
        if now >= deadline:
            return last
        if last is None and empty is not None and now - start >= empty[1] and empty[0]():
            return None
        time.sleep(POLL_S)


def alone(node: Node) -> bool:
    """No node on the domain but binform's inspection tools (this one, and others that
    look at the same time): nothing there to inspect."""
    return all(name.startswith(TOOL_PREFIX) for name, _ in node.get_node_names_and_namespaces())


def discovered(
    node: Node, args: argparse.Namespace, fetch: Callable[[], T], ready: Callable[[T], bool] = bool
) -> T | None:
    """:func:`settled` with the command's ``--timeout`` and ``--settle``, giving up after
    ``--empty-after`` s on a domain where no other node is discovered at all."""
    return settled(fetch, args.timeout, args.settle, ready, (lambda: alone(node), args.empty_after))


def nothing_found(what: str, timeout: float, node: Node, after: float) -> InspectError:
    """What a command says when discovery found nothing: on an empty domain (no other node
    after ``after`` s), or within ``timeout``."""
    domain = os.environ.get("ROS_DOMAIN_ID", "0")
    if alone(node):
        what, timeout = f"{what}: no node at all", after
    return InspectError(
        f"{what} on ROS_DOMAIN_ID {domain} within {timeout:g} s. Is a run "
        f"active there (binform run SCENARIO --out DIR --domain-id {domain})? "
        f"Check ROS_DOMAIN_ID (or --domain-id) and ROS_AUTOMATIC_DISCOVERY_RANGE, "
        f"or wait longer with --timeout (--empty-after on an empty domain)"
    )


def full_topic(name: str) -> str:
    """'/x/y' for 'x/y' or '/x/y' (the root namespace); UsageError if it is not a valid name."""

    topic = name if name.startswith("/") else "/" + name
    try:
        validate_full_topic_name(topic)
    except InvalidTopicNameException as exc:
        raise UsageError(f"{name!r} is not a valid topic name: {exc}") from None
    return topic


def hidden(name: str) -> bool:
    return any(token.startswith("_") for token in name.split("/"))


# -- topic list / info -------------------------------------------------------------------
def own(node: Node) -> tuple[str, str]:
    return node.get_name(), node.get_namespace()


def foreign(node: Node, endpoints: Sequence[Any]) -> list[Any]:
    """The endpoints that are not this command's own node's (its /parameter_events)."""
    me = own(node)
    return [e for e in endpoints if (e.node_name, e.node_namespace) != me]


def tool_only_topics(node: Node) -> set[str]:
    """Topics that only hidden nodes (this command, other binform/ros2 tools: '_...') use,
    e.g. the /parameter_events every rclpy node publishes."""

    tools = {
        (name, ns) for name, ns in node.get_node_names_and_namespaces() if name.startswith("_")
    } | {own(node)}
    candidates: set[str] = set()
    for name, ns in tools:
        try:
            candidates |= {t for t, _ in node.get_publisher_names_and_types_by_node(name, ns)}
            candidates |= {t for t, _ in node.get_subscriber_names_and_types_by_node(name, ns)}
        except NodeNameNonExistentError:
            continue
    return {
        t
        for t in candidates
        if all(
            # a tool's, or one discovery has not named yet ("_NODE_NAME_UNKNOWN_": another
            # tool starting up at the same time, as in test_nothing_to_inspect)
            (e.node_name, e.node_namespace) in tools or e.node_name == UNKNOWN_NODE
            for e in [
                *node.get_publishers_info_by_topic(t),
                *node.get_subscriptions_info_by_topic(t),
            ]
        )
    }


def topics_and_types(node: Node, include_hidden: bool) -> list[tuple[str, list[str]]]:
    """Discovered topics and their types, without those only tools use."""
    tools_only = tool_only_topics(node)
    return sorted(
        (name, sorted(types))
        for name, types in node.get_topic_names_and_types()
        if (include_hidden or not hidden(name)) and name not in tools_only
    )


def graph_nodes(node: Node) -> list[tuple[str, str]]:
    """Every discovered (name, namespace): part of what must settle before answering."""
    return sorted(node.get_node_names_and_namespaces())


@guarded
def cmd_topic_list(args: argparse.Namespace) -> int:
    with ros_session(args.domain_id, "topic_list") as node:
        found = discovered(
            node,
            args,
            lambda: (topics_and_types(node, args.include_hidden_topics), graph_nodes(node)),
            ready=lambda v: bool(v[0]),
        )
        if not found:
            raise nothing_found("no topics discovered", args.timeout, node, args.empty_after)
    for name, types in found[0]:
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return EXIT_OK


def _qos_lines(qos: Any) -> list[str]:

    history = (
        f"{qos.history.name} ({qos.depth})"
        if qos.history == HistoryPolicy.KEEP_LAST
        else qos.history.name
    )
    return [
        "QoS profile:",
        f"  Reliability: {qos.reliability.name}",
        f"  History (Depth): {history}",
        f"  Durability: {qos.durability.name}",
        f"  Lifespan: {qos.lifespan}",
        f"  Deadline: {qos.deadline}",
        f"  Liveliness: {qos.liveliness.name}",
        f"  Liveliness lease duration: {qos.liveliness_lease_duration}",
    ]


def endpoint_text(info: Any) -> str:
    """One endpoint as ``ros2 topic info -v`` prints it."""
    gid = ".".join(f"{b:02x}" for b in info.endpoint_gid)
    return "\n".join(
        [
            f"Node name: {info.node_name}",
            f"Node namespace: {info.node_namespace}",
            f"Topic type: {info.topic_type}",
            f"Topic type hash: {info.topic_type_hash}",
            f"Endpoint type: {info.endpoint_type.name}",
            f"GID: {gid}",
            *_qos_lines(info.qos_profile),
        ]
    )


def _endpoint_key(info: Any) -> tuple:
    return (
        info.endpoint_type.name,
        info.node_namespace,
        info.node_name,
        info.topic_type,
        tuple(info.endpoint_gid),
    )


@guarded
def cmd_topic_info(args: argparse.Namespace) -> int:
    topic = full_topic(args.topic)
    with ros_session(args.domain_id, "topic_info") as node:
        found = discovered(
            node,
            args,
            lambda: (
                sorted(foreign(node, node.get_publishers_info_by_topic(topic)), key=_endpoint_key),
                sorted(
                    foreign(node, node.get_subscriptions_info_by_topic(topic)), key=_endpoint_key
                ),
                graph_nodes(node),
            ),
            ready=lambda v: bool(v[0] or v[1]),
        )
        if found is None:
            what = f"no publisher or subscription of {topic} discovered"
            raise nothing_found(what, args.timeout, node, args.empty_after)
    pubs, subs, _ = found
    types = sorted({i.topic_type for i in [*pubs, *subs]})
    if not args.verbose:
        print(
            f"Type: {', '.join(types)}\nPublisher count: {len(pubs)}\n"
            f"Subscription count: {len(subs)}"
        )
        return EXIT_OK
    print(f"Type: {', '.join(types)}\n\nPublisher count: {len(pubs)}\n")
    for info in pubs:
        print(endpoint_text(info) + "\n")
    print(f"Subscription count: {len(subs)}\n")
    for info in subs:
        print(endpoint_text(info) + "\n")
    return EXIT_OK


# -- echo / hz: subscriptions that adapt to the publishers -------------------------------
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
        lambda: sorted(node.get_publishers_info_by_topic(topic), key=_endpoint_key),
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

    return yaml.safe_dump(
        to_plain(msg), sort_keys=False, default_flow_style=False, allow_unicode=True, width=math.inf
    )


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


# -- node list / info --------------------------------------------------------------------
def full_node_name(namespace: str, name: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


def visible_nodes(node: Node, include_hidden: bool) -> list[str]:
    own = full_node_name(node.get_namespace(), node.get_name())
    return sorted(
        {
            full_node_name(ns, name)
            for name, ns in node.get_node_names_and_namespaces()
            if full_node_name(ns, name) != own and (include_hidden or not hidden(name))
        }
    )


@guarded
def cmd_node_list(args: argparse.Namespace) -> int:
    with ros_session(args.domain_id, "node_list") as node:
        found = discovered(node, args, lambda: visible_nodes(node, args.all))
        if not found:
            raise nothing_found("no nodes discovered", args.timeout, node, args.empty_after)
    print("\n".join(found))
    return EXIT_OK


def split_node_name(text: str) -> tuple[str, str]:
    """('/ns', 'name') of '/ns/name', 'ns/name' or 'name'."""
    from rclpy.exceptions import InvalidNamespaceException, InvalidNodeNameException  # noqa

    full = text if text.startswith("/") else "/" + text
    namespace, _, name = full.rpartition("/")
    namespace = namespace or "/"
    try:
        validate_namespace(namespace)
        validate_node_name(name)
    except (InvalidNamespaceException, InvalidNodeNameException) as exc:
        raise UsageError(f"{text!r} is not a valid node name: {exc}") from None
    return namespace, name


def node_interfaces(
    node: Node, name: str, namespace: str, include_hidden: bool
) -> dict[str, list[tuple[str, list[str]]]] | None:
    """Subscribers, publishers, service servers and clients of a node; None if unknown."""

    queries = {
        "Subscribers": node.get_subscriber_names_and_types_by_node,
        "Publishers": node.get_publisher_names_and_types_by_node,
        "Service Servers": node.get_service_names_and_types_by_node,
        "Service Clients": node.get_client_names_and_types_by_node,
    }
    try:
        return {
            title: sorted(
                (topic, sorted(types))
                for topic, types in query(name, namespace)
                if include_hidden or not hidden(topic)
            )
            for title, query in queries.items()
        }
    except NodeNameNonExistentError:
        return None


@guarded
def cmd_node_info(args: argparse.Namespace) -> int:
    namespace, name = split_node_name(args.node)
    full = full_node_name(namespace, name)
    with ros_session(args.domain_id, "node_info") as node:
        found = discovered(
            node,
            args,
            lambda: node_interfaces(node, name, namespace, args.include_hidden),
            ready=lambda v: v is not None,
        )
        if found is None:
            others = visible_nodes(node, False)
            waited = args.empty_after if alone(node) else args.timeout
            raise InspectError(
                f"node {full} not found within {waited:g} s on "
                f"ROS_DOMAIN_ID {os.environ.get('ROS_DOMAIN_ID', '0')}; "
                f"nodes seen: {', '.join(others) or 'none'} (binform node list)"
            )
        twins = sum(full_node_name(ns, n) == full for n, ns in node.get_node_names_and_namespaces())
    if twins > 1:
        print(
            f"warning: {twins} nodes are named {full}; this is the union of their interfaces",
            file=sys.stderr,
        )
    print(full)
    for title, entries in found.items():
        print(f"  {title}:")
        for topic, types in entries:
            print(f"    {topic}: {', '.join(types)}")
    return EXIT_OK


# -- argparse ----------------------------------------------------------------------------
