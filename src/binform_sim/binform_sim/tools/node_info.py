"""``binform node list`` and ``binform node info``, as ``ros2 node`` prints them."""

from __future__ import annotations

import argparse
import os
import sys

from rclpy.node import Node, NodeNameNonExistentError

from binform_common.exit_codes import EXIT_OK
from binform_sim.tools.session import (
    InspectError,
    alone,
    discovered,
    full_node_name,
    guarded,
    hidden,
    nothing_found,
    ros_session,
    split_node_name,
    visible_nodes,
)


@guarded
def cmd_node_list(args: argparse.Namespace) -> int:
    with ros_session(args.domain_id, "node_list") as node:
        found = discovered(node, args, lambda: visible_nodes(node, args.all))
        if not found:
            raise nothing_found("no nodes discovered", args.timeout, node, args.empty_after)
    print("\n".join(found))
    return EXIT_OK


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
