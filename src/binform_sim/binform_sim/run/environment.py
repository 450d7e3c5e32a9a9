"""The environment of a run's nodes: domain, discovery range, transports, DDS profile."""

from __future__ import annotations

import os
from pathlib import Path

from binform_sim.run.dds_profile import PROFILES_ENV
from binform_sim.run.plan import RunOptions


def ros_environment(domain: int, options: RunOptions, profiles: Path | None) -> dict[str, str]:
    """The nodes' environment: the run's domain, discovery range, transports and the
    lockstep Fast DDS profile (unless the user set a profiles file of their own)."""
    env = dict(os.environ)
    if profiles is not None:
        env.setdefault(PROFILES_ENV, str(profiles))
    env.update(
        {
            "ROS_DOMAIN_ID": str(domain),
            "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
            "PYTHONUNBUFFERED": "1",
        }
    )
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST" if options.localhost_only else "SUBNET"
    if options.transport == "udp":
        env["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
    if options.static_peers:
        env["ROS_STATIC_PEERS"] = options.static_peers
    return env
