"""Two teams on one ROS domain: runs in two namespaces (``--namespace``) side by side, each
equal to its reference run (the one that was stopped: as far as it went), each bag holding
only its own topics, every node on the live
graph under its run's namespace (the locks that keep a namespace of a domain to one run:
tests/unit/test_domain_locks.py)."""

from __future__ import annotations

import signal
import time
from pathlib import Path

import numpy as np
import pytest

from binform_common import topics
from binform_sim.analysis.runs import load_run
from binform_sim.bag.reader import read_trajectory
from binform_sim.run.plan import bag_topics, node_names
from binform_sim.run.reference import run_reference
from binform_sim.run.summary import read_summary
from binform_sim.scenario import load_scenario
from support import (
    ShmWatch,
    SpinningNode,
    assert_prefix_of_reference,
    background_run,
    bag_counts,
    binform,
    processes_of,
    shortened,
    wait_until_stepping,
)

pytestmark = pytest.mark.integration


def assert_own_topics_and_reference(out: Path, scenario_file: Path, namespace: str) -> None:
    """The bag holds every step of the run's topics, all in ``namespace``, and nothing else;
    read back in the run's names it equals the reference run."""
    scenario = load_scenario(scenario_file)
    steps = scenario.steps + 1
    assert bag_counts(out / "bag") == {
        topics.namespaced(namespace, t): (1 if t == topics.SCENARIO else steps)
        for t, _ in bag_topics(scenario)
    }
    _, recorded = read_trajectory(out / "bag")
    reference = run_reference(scenario)
    for field in ("x", "xi", "u", "v_r", "signs"):
        assert np.max(np.abs(getattr(recorded, field) - getattr(reference, field))) <= 1e-9
    summary = read_summary(out)
    assert summary.namespace == namespace and summary.failed == []
    assert (summary.steps_done, summary.steps_done_from) == (steps, "bag")  # counted in it


def graph_of(expected: set[tuple[str, str]]) -> tuple[set[tuple[str, str]], set[str]]:
    """(node name, namespace) and topic names on the test's domain, as an rclpy node sees
    them once it has discovered the ``expected`` nodes (or after 15 s)."""
    probe = SpinningNode("namespace_probe")
    try:
        probe.start()
        deadline = time.monotonic() + 15
        while True:
            nodes = set(probe.node.get_node_names_and_namespaces())
            if expected <= nodes or time.monotonic() > deadline:
                break
            time.sleep(0.1)
        time.sleep(0.3)  # and what would come with them
        nodes = set(probe.node.get_node_names_and_namespaces())
        names = {name for name, _ in probe.node.get_topic_names_and_types()}
    finally:
        probe.close()
    return nodes, names


def test_two_teams_share_a_domain_in_two_namespaces(tmp_path, ros_domain):
    domain = ros_domain  # reserved by the test; each run takes its namespace's lock too
    # team_a: paced (a quarter of the robots' speed, not a whole core), so that it steps all
    # the while team_b runs whatever the machine's load, then stopped; team_b: start to end
    slow = shortened("a_leader_only", tmp_path, 30.0)
    run_nodes = node_names(load_scenario(slow), record=True)
    quick = shortened("d_sec5_observer", tmp_path, 0.4)
    a_out, b_out = tmp_path / "a", tmp_path / "b"
    with ShmWatch() as shm:
        a = background_run(
            slow, a_out, domain, "--namespace", "team_a", "--pace", "0.25", "--no-analysis",
            "--placement", "single+agent_1",  # agent_1 alone: its own process's ROS arguments
        )  # fmt: skip
        try:
            wait_until_stepping(a_out, a)
            nodes, names = graph_of({(n, "/team_a") for n in run_nodes})
            b = binform(
                "run", str(quick), "--out", str(b_out), "--domain-id", str(domain), "--quiet",
                "--namespace", "/lab/team_b/", "--placement", "single", "--no-analysis",
            )  # fmt: skip
            assert a.poll() is None  # team_b ran start to end while team_a was stepping
        finally:
            a.send_signal(signal.SIGINT)
            _, a_err = a.communicate(timeout=60)
    assert a.returncode == 130, a_err  # interrupted: its bag closed, every step it took
    assert b.returncode == 0
    assert_own_topics_and_reference(b_out, quick, "/lab/team_b")
    steps = assert_prefix_of_reference(a_out / "bag", slow)  # what it did meanwhile
    assert set(bag_counts(a_out / "bag")) == {
        topics.namespaced("/team_a", t) for t, _ in bag_topics(load_scenario(slow))
    }
    summary = read_summary(a_out)
    assert summary.namespace == "/team_a" and summary.steps_done == steps > 0
    assert processes_of(a_out) == processes_of(b_out) == [] and shm.left_behind() == []

    # the analysis reads a namespaced bag in the run's names, as any other run's
    loaded = load_run(a_out)
    assert loaded.source == "bag" and loaded.topics is not None
    assert {t: v["type"] for t, v in loaded.topics.items()} == dict(bag_topics(load_scenario(slow)))

    # On the live graph: team_a's nodes under /team_a only, its topics under /team_a
    assert {(n, "/team_a") for n in run_nodes} <= nodes
    assert not {(n, "/") for n in run_nodes} & nodes
    assert {"/team_a/clock", "/team_a/agent_1/odom", "/team_a/edge_1/sign"} <= names
    assert not {"/clock", "/agent_1/odom", "/edge_1/sign"} & names

    # What a namespaced run writes for its users: the layout names its own topics
    layout = (a_out / "foxglove_layout.json").read_text()
    assert '"/team_a/agent_5/odom"' in layout and '"/agent_1/odom"' not in layout
    params = (a_out / "params" / "agent_1.yaml").read_text()
    assert params.startswith("/team_a/agent_1:")
