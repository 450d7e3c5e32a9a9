"""``binform topic list`` and ``binform topic info [-v]``, as ``ros2 topic`` prints them."""

from __future__ import annotations

import argparse
from typing import Any

from rclpy.qos import HistoryPolicy

from binform_common.exit_codes import EXIT_OK
from binform_sim.tools.session import (
    discovered,
    endpoint_key,
    foreign,
    full_topic,
    graph_nodes,
    guarded,
    nothing_found,
    ros_session,
    topics_and_types,
)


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


@guarded
def cmd_topic_info(args: argparse.Namespace) -> int:
    topic = full_topic(args.topic)
    with ros_session(args.domain_id, "topic_info") as node:
        found = discovered(
            node,
            args,
            lambda: (
                sorted(foreign(node, node.get_publishers_info_by_topic(topic)), key=endpoint_key),
                sorted(
                    foreign(node, node.get_subscriptions_info_by_topic(topic)), key=endpoint_key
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
