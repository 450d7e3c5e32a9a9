"""Where the nodes of a run go: one process each, one container, or K containers."""

from __future__ import annotations

import pytest

from binform_sim.run.plan import AUTO_PER_NODE_MAX, containers, processes

NODES = [f"agent_{i}" for i in range(1, 8)] + ["coarse_sensor", "plant_sim", "recorder"]


def test_per_node_is_one_process_each_with_the_plant_last() -> None:
    placed = processes(NODES, "per-node", 7)
    assert all(hosted == [name] for name, hosted in placed.items())
    assert set(placed) == set(NODES) and list(placed)[-1] == "plant_sim"


def test_single_hosts_everything_in_one_container() -> None:
    assert processes(NODES, "single", 7) == {
        "container_1": NODES[:7] + ["recorder", "coarse_sensor", "plant_sim"]
    }


@pytest.mark.parametrize("k", [2, 3, 7])
def test_k_containers_deal_the_agents_and_host_every_node_once(k: int) -> None:
    placed = processes(NODES, str(k), 7)
    hosted = [node for group in placed.values() for node in group]
    assert sorted(hosted) == sorted(NODES)
    assert len(placed) == min(k, 7)  # no empty container
    agents = [[n for n in group if n.startswith("agent_")] for group in placed.values()]
    assert max(map(len, agents)) - min(map(len, agents)) <= 1
    assert "plant_sim" in list(placed.values())[-1]  # started last


def test_nodes_named_after_a_plus_run_alone_and_the_rest_is_grouped() -> None:
    assert processes(NODES, "single+r", 7) == {
        "recorder": ["recorder"],
        "container_1": NODES[:7] + ["coarse_sensor", "plant_sim"],
    }
    placed = processes(NODES, "single+agent_3+plant_sim", 7)
    assert placed["agent_3"] == ["agent_3"] and placed["plant_sim"] == ["plant_sim"]
    assert list(placed)[-1] == "plant_sim"  # still started last
    others = [n for n in NODES[:7] if n != "agent_3"]
    assert placed["container_1"] == others + ["recorder", "coarse_sensor"]
    two = processes(NODES, "2+coarse_sensor", 7)
    assert sorted(n for group in two.values() for n in group) == sorted(NODES)
    assert two["coarse_sensor"] == ["coarse_sensor"] and len(two) == 3
    assert processes(NODES, "per-node+agent_1", 7) == processes(NODES, "per-node", 7)
    no_recorder = [n for n in NODES if n != "recorder"]  # --no-record: +r asks for nothing
    assert processes(no_recorder, "single+r", 7) == processes(no_recorder, "single", 7)


@pytest.mark.parametrize(
    ("placement", "named"),
    [("single+agent_9", "no node agent_9"), ("single+r+recorder", "a node twice")],
)
def test_a_node_after_a_plus_must_be_one_of_the_run(placement: str, named: str) -> None:
    with pytest.raises(ValueError, match=named) as error:
        processes(NODES, placement, 7)
    assert "agent_1" in str(error.value) and "plant_sim" in str(error.value)  # what there is


def test_more_containers_than_agents_are_refused() -> None:
    with pytest.raises(ValueError, match="12 containers for 7 agents; give at most 7"):
        processes(NODES, "12", 7)
    # the agents named after a '+' are not there to be dealt: 7 - 3 left for 5 containers
    named = "5+agent_1+agent_2+agent_3"
    with pytest.raises(ValueError, match="5 containers for the 4 agent.s. not named after"):
        processes(NODES, named, 7)
    assert len(processes(NODES, "4+agent_1+agent_2+agent_3", 7)) == 3 + 4
    # nor are the agents left to be started by hand (--external): 7 - 2 for 6 containers
    started = [n for n in NODES if n not in ("agent_6", "agent_7")]
    with pytest.raises(
        ValueError, match="6 containers for the 5 agents started here; give at most 5"
    ):
        processes(started, "6", 7)
    assert len(processes(started, "5", 7)) == 5


def test_auto_groups_beyond_the_documented_team_size() -> None:
    assert containers("auto", AUTO_PER_NODE_MAX) is None
    assert containers("auto", AUTO_PER_NODE_MAX + 1) == 1
    with pytest.raises(ValueError, match="placement"):
        containers("0", 5)


def test_memory_estimate_follows_the_placement_and_refuses_what_cannot_fit() -> None:
    from binform_sim.run.capacity import PROCESS_MB, memory_estimate_mb, memory_problem

    nodes = [f"agent_{i}" for i in range(1, 1001)] + ["coarse_sensor", "plant_sim", "recorder"]
    per_node = processes(nodes, "per-node", 1000)
    single = processes(nodes, "single", 1000)
    assert memory_estimate_mb(per_node, 1000) >= 1003 * PROCESS_MB  # ~74 GB
    assert memory_estimate_mb(single, 1000) < memory_estimate_mb(per_node, 1000) / 10
    problem = memory_problem(per_node, 1000, single, free_mb=24 * 1024)
    assert problem is not None
    assert "N = 1000 agents in 1003 processes" in problem and "--placement single" in problem
    assert memory_problem(single, 1000, single, free_mb=24 * 1024) is None
    tiny = memory_problem(single, 1000, single, free_mb=1024)
    assert tiny is not None and "fewer agents" in tiny


def test_available_memory_is_read_from_meminfo(tmp_path) -> None:
    from binform_sim.run.capacity import available_mb

    meminfo = tmp_path / "meminfo"
    meminfo.write_text("MemTotal:  25165824 kB\nMemAvailable:  2097152 kB\n")
    assert available_mb(meminfo) == 2048.0
    assert available_mb(tmp_path / "missing") is None
