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


@pytest.mark.parametrize("k", [2, 3, 7, 12])
def test_k_containers_deal_the_agents_and_host_every_node_once(k: int) -> None:
    placed = processes(NODES, str(k), 7)
    hosted = [node for group in placed.values() for node in group]
    assert sorted(hosted) == sorted(NODES)
    assert len(placed) == min(k, 7)  # no empty container
    agents = [[n for n in group if n.startswith("agent_")] for group in placed.values()]
    assert max(map(len, agents)) - min(map(len, agents)) <= 1
    assert "plant_sim" in list(placed.values())[-1]  # started last


def test_auto_groups_beyond_the_documented_team_size() -> None:
    assert containers("auto", AUTO_PER_NODE_MAX) is None
    assert containers("auto", AUTO_PER_NODE_MAX + 1) == 1
    with pytest.raises(ValueError, match="placement"):
        containers("0", 5)
