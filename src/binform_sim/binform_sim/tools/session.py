"""What every graph tool shares (``binform topic``, ``node``, ``param``, ``bag record``,
``bag play``, the domain probe): a ROS session on rclpy alone, discovery that waits until
the graph settled, names, and the errors with their exit codes.

The PyPI rclpy ships no ros2 command line, so binform rebuilds the ros2 CLI's graph tools
on rclpy's graph API (:mod:`.topic_info`, :mod:`.echo`, :mod:`.node_info`). There is no
daemon: each command starts a node, waits until discovery has settled (the answer stopped
changing for ``--settle`` s) or ``--timeout`` s have passed, answers and exits. Unless the
environment says otherwise the commands discover the way ``binform run`` does (localhost
only, UDPv4); ROS_DOMAIN_ID comes from the environment or ``--domain-id``.

Exit codes: 0 success, 1 nothing to inspect (nothing discovered in time), 2 invalid
arguments, 130 interrupted (Ctrl-C, no traceback).
"""

from __future__ import annotations

import argparse
import faulthandler
import os
import signal
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, TypeVar

from rclpy.exceptions import InvalidTopicNameException
from rclpy.node import Node, NodeNameNonExistentError
from rclpy.parameter import Parameter
from rclpy.validate_full_topic_name import validate_full_topic_name
from rclpy.validate_namespace import validate_namespace
from rclpy.validate_node_name import validate_node_name

from binform_common.exit_codes import EXIT_FAILED, EXIT_INVALID, EXIT_OK
from binform_common.ros.process import ros_context, tear_down
from binform_sim.tools.streams import native_output_to_stderr

UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"  # rmw's name for an endpoint whose node is not known yet
POLL_S = 0.1
STOP_S = 20.0  # from Ctrl-C to the end of a command, teardown included
T = TypeVar("T")


class InspectError(RuntimeError):
    """Nothing to inspect: exit 1 with a message that says what is missing and what to try."""

    reported = False  # said on stderr already (report)


class UsageError(ValueError):
    """Invalid arguments found after parsing: exit 2."""

    reported = False  # said on stderr already (report)


def report(exc: InspectError | UsageError) -> None:
    """``error: ...`` on stderr, once: :func:`ros_session` says it before its teardown, which
    rclpy has been seen to hang in (the watchdog then ends the process, exit 1, and the
    error would be lost), :func:`guarded` otherwise."""
    if not exc.reported:
        print(f"error: {exc}", file=sys.stderr, flush=True)
        exc.reported = True


def guarded(func: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Errors to stderr with the exit code of their kind (1 nothing found, 2 bad arguments)."""

    def run(args: argparse.Namespace) -> int:
        previous = signal.signal(signal.SIGINT, _interrupted)
        try:
            return func(args)
        except UsageError as exc:
            report(exc)
            return EXIT_INVALID
        except InspectError as exc:
            report(exc)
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


TOOL_PREFIX = "_binform_"  # the hidden node of every inspection tool


@contextmanager
def ros_session(domain_id: int | None, role: str) -> Iterator[Node]:
    """A private rclpy context and one hidden node (no rosout, no parameter or type
    description services); torn down however the block ends. The middleware's log goes to
    standard error, out of the answer (:mod:`.streams`)."""
    native_output_to_stderr()
    discovery_defaults()
    domain = domain_of(domain_id)
    if not 0 <= domain <= 232:
        raise UsageError(f"ROS domain {domain} is outside 0..232")
    os.environ["ROS_DOMAIN_ID"] = str(domain)  # what rcl reads, and what errors name

    context = ros_context(domain_id=domain)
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
    except (InspectError, UsageError) as exc:
        report(exc)  # before a teardown that may not end
        raise
    finally:
        tear_down(context, [node] if node is not None else [])  # within TEARDOWN_S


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


def full_node_name(namespace: str, name: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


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


def visible_nodes(node: Node, include_hidden: bool) -> list[str]:
    own = full_node_name(node.get_namespace(), node.get_name())
    return sorted(
        {
            full_node_name(ns, name)
            for name, ns in node.get_node_names_and_namespaces()
            if full_node_name(ns, name) != own and (include_hidden or not hidden(name))
        }
    )


def endpoint_key(info: Any) -> tuple[Any, ...]:
    """An endpoint's sort key: kind, node, type, GID."""
    return (
        info.endpoint_type.name,
        info.node_namespace,
        info.node_name,
        info.topic_type,
        tuple(info.endpoint_gid),
    )
