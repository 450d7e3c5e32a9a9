"""Agents on separate hosts over DDS: Linux network namespaces joined by veth links stand in
for hosts, one component container on each (the plant sim and the sensor with two agents,
two agents, one agent with the recorder); every namespace has only its link's address (no
loopback shortcut to the others), discovery is by unicast to static peers, and the run
equals the reference run. Needs root and iproute2 (`ip netns`); the namespaces and links are
removed whatever happens."""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from binform_sim.bag.reader import read_trajectory
from binform_sim.run.reference import run_reference
from binform_sim.run.summary import read_summary
from binform_sim.scenario import load_scenario
from support import binform, processes_of, shortened

pytestmark = [
    pytest.mark.integration,
    pytest.mark.skipif(
        os.geteuid() != 0 or shutil.which("ip") is None,
        reason="network namespaces need root and iproute2",
    ),
]
SUBNET = "10.77.{}.{}"  # addresses on the links of namespaces this test makes, nowhere else


def ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True)


@pytest.fixture()
def hosts() -> Iterator[dict[str, str]]:
    """Three namespaces: h0 (with a bridge) and h1, h2 linked to it; name -> address."""
    tag = f"bf{os.getpid() % 100000}"
    names = {f"{tag}h{k}": SUBNET.format(os.getpid() % 250, k + 1) for k in range(3)}
    made: list[str] = []
    try:
        for ns in names:
            ip("netns", "add", ns)
            made.append(ns)
            ip("-n", ns, "link", "set", "lo", "up")
        hub = next(iter(names))
        ip("-n", hub, "link", "add", "br0", "type", "bridge")
        ip("-n", hub, "addr", "add", f"{names[hub]}/24", "dev", "br0")
        ip("-n", hub, "link", "set", "br0", "up")
        for k, ns in enumerate(list(names)[1:], start=1):
            ip(
                "link",
                "add",
                f"{tag}a{k}",
                "netns",
                hub,
                "type",
                "veth",
                "peer",
                "name",
                f"{tag}b{k}",
                "netns",
                ns,
            )
            ip("-n", hub, "link", "set", f"{tag}a{k}", "master", "br0", "up")
            ip("-n", ns, "addr", "add", f"{names[ns]}/24", "dev", f"{tag}b{k}")
            ip("-n", ns, "link", "set", f"{tag}b{k}", "up")
        for ns in names:
            ip(
                "-n",
                ns,
                "route",
                "add",
                "224.0.0.0/4",
                "dev",
                "br0" if ns == hub else f"{tag}b{list(names).index(ns)}",
            )
        yield names
    finally:
        for ns in made:
            pids = subprocess.run(
                ["ip", "netns", "pids", ns], capture_output=True, text=True
            ).stdout.split()
            for pid in pids:
                subprocess.run(["kill", "-9", pid], capture_output=True)
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)


def test_agents_on_other_hosts_equal_the_reference_run(
    tmp_path: Path, ros_domain: int, hosts: dict[str, str]
) -> None:
    scenario_file = shortened("d_sec5_observer", tmp_path, duration=0.5)
    h0, h1, h2 = hosts
    # three containers (--placement 3), one per host: the plant sim, the sensor and agents 1
    # and 4 on h0; agents 2 and 5 on h1; agent 3 and the recorder on h2. Within a host the
    # nodes exchange messages in-process, across hosts over the links.
    where = {"container_1": h0, "container_2": h1, "container_3": h2}
    prefixes = [
        arg for node, ns in where.items() for arg in ("--prefix", f"{node}=ip netns exec {ns}")
    ]
    out = tmp_path / "run"
    result = binform(
        "run",
        str(scenario_file),
        "--out",
        str(out),
        "--domain-id",
        str(ros_domain),
        "--placement",
        "3",
        "--subnet",
        "--static-peers",
        ";".join(hosts.values()),
        *prefixes,
        "--quiet",
        timeout=300,
    )
    summary = read_summary(out)
    assert summary.placement == {
        "container_2": ["agent_2", "agent_5"],
        "container_3": ["agent_3", "recorder"],
        "container_1": ["agent_1", "agent_4", "coarse_sensor", "plant_sim"],
    }, result.stderr
    scenario = load_scenario(scenario_file)
    _, distributed = read_trajectory(out / "bag")
    reference = run_reference(scenario)
    for field in ("x", "xi", "u", "v_r", "signs"):
        assert np.array_equal(getattr(distributed, field), getattr(reference, field))
    # the nodes really ran in their namespaces, and talked over the links
    logs = out / "logs"
    assert (logs / "container_3.log").is_file()
    for ns in hosts:
        assert (
            subprocess.run(
                ["ip", "netns", "pids", ns], capture_output=True, text=True
            ).stdout.split()
            == []
        )  # nothing left running
    stats = subprocess.run(
        ["ip", "-n", h0, "-s", "link", "show", "br0"], capture_output=True, text=True, check=True
    ).stdout
    rx_bytes = int(stats.split("RX:")[1].split("\n")[1].split()[0])
    assert rx_bytes > 100_000, stats  # the agents' commands crossed the bridge
    assert processes_of(out) == []
