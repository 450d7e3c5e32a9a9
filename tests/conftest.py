"""Shared fixtures: paths, the paper's scenarios, and a private ROS domain per test.

Integration tests start real nodes in real processes (``binform run``) and, where they look
at the live graph, an ordinary rclpy node on the same domain.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from binform_sim.run.domains import claimed_domain

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "config" / "paper"
PAPER_RUNS = [
    "a_leader_only",
    "b_case1_constant_disturbance",
    "c_case2_harmonic_tree",
    "d_sec5_observer",
]


@pytest.fixture(scope="session")
def paper_dir() -> Path:
    return PAPER


@pytest.fixture()
def ros_domain(monkeypatch: pytest.MonkeyPatch) -> Iterator[int]:
    """A ROS_DOMAIN_ID no other binform run holds, set (with localhost-only discovery and
    the UDP transport the runs use) in this process's environment."""
    with claimed_domain() as domain:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
        monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        monkeypatch.setenv("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
        monkeypatch.setenv("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
        yield domain
