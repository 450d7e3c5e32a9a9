"""``binform param list/get/dump NODE``: what a running node was given, as ``ros2 param``
prints it, through the node's parameter services (rcl_interfaces ListParameters and
GetParameters). binform's nodes serve their parameters, read-only
(binform_common.ros.node.refuse_changes): ``ros2 param set`` gets the reason why. The nodes
of a container of more than SERVED_UP_TO nodes serve none of their own; the container's
node serves them all, each under its node's name (binform_common.ros.container.
parameters_node), and is asked instead.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

import yaml
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node, NodeNameNonExistentError

from binform_common.exit_codes import EXIT_OK
from binform_common.ros.container import HOSTED
from binform_common.ros.node import SERVED_UP_TO
from binform_sim.tools.session import (
    InspectError,
    alone,
    full_node_name,
    guarded,
    nothing_found,
    ros_session,
    split_node_name,
)

_VALUES = {  # ParameterValue type -> (field, ros2 param get's words)
    ParameterType.PARAMETER_BOOL: ("bool_value", "Boolean value is"),
    ParameterType.PARAMETER_INTEGER: ("integer_value", "Integer value is"),
    ParameterType.PARAMETER_DOUBLE: ("double_value", "Double value is"),
    ParameterType.PARAMETER_STRING: ("string_value", "String value is"),
    ParameterType.PARAMETER_BYTE_ARRAY: ("byte_array_value", "Byte values are"),
    ParameterType.PARAMETER_BOOL_ARRAY: ("bool_array_value", "Boolean values are"),
    ParameterType.PARAMETER_INTEGER_ARRAY: ("integer_array_value", "Integer values are"),
    ParameterType.PARAMETER_DOUBLE_ARRAY: ("double_array_value", "Double values are"),
    ParameterType.PARAMETER_STRING_ARRAY: ("string_array_value", "String values are"),
}


def plain(value: ParameterValue) -> Any:
    """A ParameterValue as a Python value (None if not set)."""
    if value.type not in _VALUES:
        return None
    got = getattr(value, _VALUES[value.type][0])
    return got if value.type <= ParameterType.PARAMETER_STRING else list(got)


def get_text(value: ParameterValue) -> str:
    """``ros2 param get``'s line: ``Double value is: 0.001``."""
    if value.type not in _VALUES:
        return "Parameter not set."
    field, words = _VALUES[value.type]
    got = getattr(value, field)
    return f"{words}: {got if value.type <= ParameterType.PARAMETER_STRING else list(got)}"


def nested(values: dict[str, Any]) -> dict[str, Any]:
    """{"a.b": 1} -> {"a": {"b": 1}}, as ``ros2 param dump`` writes dotted names."""
    out: dict[str, Any] = {}
    for name in sorted(values):
        *parents, leaf = name.split(".")
        level = out
        for part in parents:
            level = level.setdefault(part, {})
        level[leaf] = values[name]
    return out


def _call(node: Node, service: type, name: str, request: Any, timeout: float) -> Any:
    """One service call, waited for at most ``timeout`` s; InspectError if no answer."""
    client = node.create_client(service, name)
    try:
        if not client.wait_for_service(timeout_sec=timeout):
            raise InspectError(f"{name} is not served (any more) on ROS_DOMAIN_ID {_domain()}")
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        future = client.call_async(request)
        executor.spin_until_future_complete(future, timeout_sec=timeout)
        executor.shutdown(timeout_sec=0)
        if not future.done() or future.result() is None:
            raise InspectError(f"{name} did not answer within {timeout:g} s")
        return future.result()
    finally:
        node.destroy_client(client)


def _domain() -> str:
    return os.environ.get("ROS_DOMAIN_ID", "0")


LIST = "/list_parameters"


def server_of(
    node: Node, target: str, timeout: float, empty_after: float | None = None
) -> tuple[str, str]:
    """(the node that serves ``target``'s parameters, the prefix of their names there):
    ``target`` itself, or, once ``target`` is discovered without parameter services of its
    own, the container hosting it (its names ``agent_7.dt``): the node of ``target``'s
    namespace whose HOSTED parameter names it; InspectError after ``timeout`` s, or after
    ``empty_after`` s on a domain with no other node at all (--empty-after)."""
    namespace, _, name = target.rpartition("/")
    asked: set[str] = set()
    start = time.monotonic()
    deadline = start + timeout
    while True:
        try:
            own = {s for s, _ in node.get_service_names_and_types_by_node(name, namespace or "/")}
        except NodeNameNonExistentError:  # not discovered (yet)
            own = set()
        if f"{target}{LIST}" in own:
            return target, ""
        served = (
            [s for s, _ in node.get_service_names_and_types() if s.endswith(LIST)] if own else []
        )
        for host in (s.removesuffix(LIST) for s in served):
            if host.rpartition("/")[0] != namespace or host in asked:
                continue
            asked.add(host)
            request = GetParameters.Request(names=[HOSTED])
            # what is left of the timeout (a loaded machine delays a first answer by seconds)
            left = max(deadline - time.monotonic(), 2.0)
            values = _call(node, GetParameters, f"{host}/get_parameters", request, left).values
            if values and name in values[0].string_array_value:  # unset: no such list
                return host, f"{name}."
        now = time.monotonic()
        if empty_after is not None and now - start >= empty_after and alone(node):
            raise nothing_found(f"no node {target} discovered", timeout, node, empty_after)
        if now >= deadline:
            raise InspectError(
                f"no node serves the parameters of {target} within {timeout:g} s on "
                f"ROS_DOMAIN_ID {_domain()} (binform node list shows the nodes; a container "
                f"of more than {SERVED_UP_TO} nodes serves its nodes' parameters from its "
                f"own node, e.g. /container_1)"
            )
        time.sleep(0.1)


def parameters_of(
    node: Node,
    target: str,
    timeout: float,
    names: list[str] | None = None,
    empty_after: float | None = None,
) -> dict[str, ParameterValue]:
    """{name: value} of node ``target`` (every parameter, or ``names``), from the node or
    from the container that serves its parameters (:func:`server_of`)."""
    server, prefix = server_of(node, target, timeout, empty_after)
    if names is None:
        request = ListParameters.Request(prefixes=[prefix[:-1]] if prefix else [])
        listed = _call(node, ListParameters, f"{server}{LIST}", request, timeout)
        names = sorted(n.removeprefix(prefix) for n in listed.result.names)
    request = GetParameters.Request(names=[prefix + n for n in names])
    got = _call(node, GetParameters, f"{server}/get_parameters", request, timeout)
    if len(got.values) != len(names):  # a name the node does not have: no values at all
        raise InspectError(
            f"{target} has no parameter {', '.join(names)} (binform param list {target})"
        )
    return dict(zip(names, got.values))


def _target(args: argparse.Namespace) -> str:
    return full_node_name(*split_node_name(args.node))


@guarded
def cmd_param_list(args: argparse.Namespace) -> int:
    with ros_session(args.domain_id, "param_list") as node:
        target = _target(args)
        values = parameters_of(node, target, args.timeout, empty_after=args.empty_after)
    for name in sorted(values):
        print(f"  {name}")
    return EXIT_OK


@guarded
def cmd_param_get(args: argparse.Namespace) -> int:
    with ros_session(args.domain_id, "param_get") as node:
        target = _target(args)
        value = parameters_of(node, target, args.timeout, [args.name], args.empty_after)[args.name]
    print(get_text(value))
    return EXIT_OK


@guarded
def cmd_param_dump(args: argparse.Namespace) -> int:
    with ros_session(args.domain_id, "param_dump") as node:
        target = _target(args)
        got = parameters_of(node, target, args.timeout, empty_after=args.empty_after)
        values = {n: plain(v) for n, v in got.items()}
    print(yaml.safe_dump({target: {"ros__parameters": nested(values)}}, sort_keys=False), end="")
    return EXIT_OK
