"""Who is on a ROS domain before a run starts there: ``python -m
binform_sim.tools.domain_probe TOPIC...`` prints JSON ``{"nodes": [...], "publishers":
{topic: [node, ...]}}`` for the given topics, after discovery has settled (ROS_DOMAIN_ID and
the discovery settings come from the environment, as the run's nodes will have them).

``binform run --domain-id D`` runs it in a child process (the launcher itself stays free of
rclpy) and refuses a domain on which something already publishes one of its topics."""

from __future__ import annotations

import json
import sys
from typing import Any

from rclpy.node import Node

from binform_sim.tools.session import full_node_name, ros_session, settled, visible_nodes

# Discovery of a participant that is there already took 0.01-2.1 s on a quiet 2-core
# machine (12 tries; 3 s missed one under load): a free domain costs the whole timeout.
PROBE_TIMEOUT_S = 5.0
PROBE_SETTLE_S = 1.0  # an answer unchanged for this long is the answer


def domain_report(node: Node, wanted: list[str]) -> dict[str, Any]:
    """Who is on the domain and who publishes ``wanted``: nodes come with participant
    discovery, their publishers with endpoint discovery a little later, so both are read."""
    publishers = {
        topic: sorted(
            full_node_name(info.node_namespace, info.node_name)
            for info in node.get_publishers_info_by_topic(topic)
        )
        for topic in wanted
    }
    return {
        "nodes": visible_nodes(node, False),
        "publishers": {t: p for t, p in publishers.items() if p},
    }


def main(argv: list[str] | None = None) -> int:
    wanted = sys.argv[1:] if argv is None else argv
    with ros_session(None, "domain_probe") as node:
        report = settled(
            lambda: domain_report(node, wanted),
            PROBE_TIMEOUT_S,
            PROBE_SETTLE_S,
            ready=lambda r: bool(r["nodes"] or r["publishers"]),
        )
        # said before the session's teardown, which rclpy has been seen to hang in
        print(json.dumps(report or {"nodes": [], "publishers": {}}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
