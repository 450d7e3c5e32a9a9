"""A component container: several binform nodes in one process, on one executor.

As in ROS 2 composition, each hosted node keeps its own name, parameters file, topics and
place on the graph; only the process (one rclpy context, one EventsExecutor, one DDS
participant) is shared. Messages between hosted nodes go through the container's in-process
bus (binform_common.ros.transport), not DDS, unless ``--no-in-process`` is given; DDS
carries them to subscribers in other processes. Node classes are named ``module:Class``
and loaded when the container starts, the way a component container loads components:

    python -m binform_common.ros.container --name group_1 \\
        --node binform_agent.node:AgentNode agent_1 DIR/params/agent_1.yaml \\
        --node binform_agent.node:AgentNode agent_2 DIR/params/agent_2.yaml
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence
from typing import Any, cast

from rclpy.node import Node
from rclpy.parameter import Parameter

from binform_common.ros.host import Host, run_host
from binform_common.ros.node import SERVED_UP_TO, BinformNode, refuse_changes
from binform_common.topics import ROOT, full_namespace, namespace_problem


def node_args(name: str, params: str, namespace: str = ROOT) -> list[str]:
    """The node-level ROS arguments of a hosted node: its name, namespace and parameters
    file."""
    return [
        "--ros-args",
        "-r",
        f"__node:={name}",
        "-r",
        f"__ns:={namespace}",
        "--params-file",
        params,
    ]


NodeClass = Callable[[Host, list[str]], BinformNode]  # a BinformNode subclass: (host, cli_args)
HOSTED = "hosted_nodes"  # the parameters node's list of the nodes whose parameters it serves


def parameters_node(host: Host, name: str, namespace: str, hosted: list[BinformNode]) -> Node:
    """The node ``name`` (the container's) that serves the parameters of every node hosted
    here, each under its node's name (``agent_7.dt``: ``ros2 param get /container_1
    agent_7.dt``; ``binform param get /agent_7 dt`` finds it by its HOSTED list), read-only
    as theirs: for a container of more than SERVED_UP_TO nodes, whose nodes serve none of
    their own (six services for the container instead of six per node)."""
    overrides = [Parameter(HOSTED, Parameter.Type.STRING_ARRAY, [n.name for n in hosted])]
    for node in hosted:
        given: dict[str, Any] = node.node.get_parameters_by_prefix("")  # name -> Parameter
        overrides += [Parameter(f"{node.name}.{k}", p.type_, p.value) for k, p in given.items()]
    served = Node(
        name,
        namespace=namespace,
        context=host.context,
        use_global_arguments=False,
        parameter_overrides=overrides,
        automatically_declare_parameters_from_overrides=True,
        enable_rosout=False,
    )
    served.add_on_set_parameters_callback(refuse_changes)
    return served


def load(spec: str) -> NodeClass:
    """The node class named ``module:Class``."""
    module, _, cls = spec.partition(":")
    kind = getattr(importlib.import_module(module), cls, None)
    if not (isinstance(kind, type) and issubclass(kind, BinformNode)):
        raise SystemExit(f"error: {spec!r} names no binform node class (module:Class)")
    return cast(NodeClass, kind)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--name", required=True, help="the container's name (its logs)")
    parser.add_argument(
        "--node",
        nargs=3,
        action="append",
        required=True,
        metavar=("CLASS", "NAME", "PARAMS"),
        help="a node to host",
    )
    parser.add_argument(
        "--no-in-process",
        dest="in_process",
        action="store_false",
        help="messages between the hosted nodes go through DDS (for comparison)",
    )
    parser.add_argument(
        "--namespace", default=ROOT, help="the ROS namespace of every hosted node (default /)"
    )
    args = parser.parse_args(argv)
    problem = namespace_problem(args.namespace)
    if problem is not None:
        parser.error(f"--namespace: {problem}")
    namespace = full_namespace(args.namespace)
    kinds = [(load(spec), name, params) for spec, name, params in args.node]

    def build(host: Host) -> list[BinformNode]:
        host.planned_nodes = len(kinds)
        nodes = [kind(host, node_args(name, params, namespace)) for kind, name, params in kinds]
        if len(nodes) > SERVED_UP_TO:
            host.serve(parameters_node(host, args.name, namespace, nodes))
        return nodes

    sys.exit(run_host(args.name, build, argv=[], in_process=args.in_process))


if __name__ == "__main__":
    main()
