"""Who is on a ROS domain before a run starts there: ``python -m
binform_sim.tools.domain_probe TOPIC...`` prints JSON ``{"nodes": [...], "publishers":
{topic: [node, ...]}}`` for the given topics, after discovery has settled (ROS_DOMAIN_ID and
the discovery settings come from the environment, as the run's nodes will have them).

``binform run --domain-id D`` runs it in a child process (the launcher itself stays free of
rclpy) and refuses a domain on which something already publishes one of its topics."""

from __future__ import annotations

import json
import sys

from binform_sim.tools.session import full_node_name, ros_session, settled, visible_nodes

PROBE_TIMEOUT_S = 3.0
PROBE_SETTLE_S = 1.0


def main(argv: list[str] | None = None) -> int:
    wanted = sys.argv[1:] if argv is None else argv
    with ros_session(None, "domain_probe") as node:
        nodes = settled(lambda: visible_nodes(node, False), PROBE_TIMEOUT_S, PROBE_SETTLE_S)
        publishers = {
            topic: sorted(
                full_node_name(info.node_namespace, info.node_name)
                for info in node.get_publishers_info_by_topic(topic)
            )
            for topic in wanted
        }
    report = {"nodes": nodes or [], "publishers": {t: p for t, p in publishers.items() if p}}
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
