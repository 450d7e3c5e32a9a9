"""A run in a ROS namespace (``--namespace``), ROS-free: the names, the commands that put
every node in it, the view and the layout that follow it, and what is refused."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from binform_common import topics
from binform_common.parameters import ParameterError
from binform_sim.run.description import LaunchDescription
from binform_sim.run.plan import RunOptions, step_topics
from binform_sim.run.preflight import namespace_problem
from binform_sim.scenario import load_scenario
from binform_sim.view.config import from_parameters, view_command, view_parameters
from binform_sim.view.layout import foxglove_layout

ROOT = Path(__file__).resolve().parents[2]
RUN_A = ROOT / "config" / "paper" / "a_leader_only.yaml"


@pytest.mark.parametrize(
    ("given", "full"), [("team_a", "/team_a"), ("/lab/team_b/", "/lab/team_b"), ("/", "/")]
)
def test_a_namespace_is_normalized_and_names_every_topic(given: str, full: str) -> None:
    assert topics.namespace_problem(given) is None
    assert RunOptions(Path("out"), namespace=given).namespace == full
    inside = topics.namespaced(given, topics.odom(3))
    assert inside == ("" if full == "/" else full) + "/agent_3/odom"
    assert topics.rooted(full, inside) == "/agent_3/odom"
    assert topics.namespaced(given, topics.CLOCK).endswith("/clock")
    assert topics.fully_qualified(given, "agent_3") == ("" if full == "/" else full) + "/agent_3"
    key = topics.parameters_key(given, "agent_3")
    assert key == ("agent_3" if full == "/" else f"{full}/agent_3")
    assert topics.namespace_of(["/x", topics.namespaced(given, topics.SCENARIO)]) == full


def test_a_name_outside_the_namespace_is_left_as_it_is() -> None:
    assert topics.rooted("/team_a", "/team_ab/clock") == "/team_ab/clock"
    assert topics.rooted("/team_a", "/other/clock") == "/other/clock"
    assert topics.namespace_of(["/clock", "/agent_1/odom"]) is None


@pytest.mark.parametrize("bad", ["1team", "team a", "team-a", "a//b", "a/2b", "ä"])
def test_a_name_that_is_not_a_ros_namespace_is_refused_naming_the_fix(bad: str) -> None:
    problem = namespace_problem(bad)
    assert problem is not None and problem.startswith("--namespace: namespace")
    assert "letters, digits and underscores" in problem and "team_a" in problem


def test_every_process_of_a_namespaced_run_starts_in_its_namespace(tmp_path: Path) -> None:
    for placement in ("per-node", "single"):
        run = LaunchDescription.from_scenario(
            RUN_A, tmp_path / placement, placement=placement, namespace="team_a"
        )
        files = {name: Path(f"{name}.yaml") for name in run.nodes}
        for process, hosted in run.placement().items():
            command = run.process_command(process, hosted, files)
            if hosted == [process]:  # alone: the process's own ROS arguments
                ros_args = command[command.index("--ros-args") + 1 :]
                assert ros_args == [
                    "-r", f"__node:={process}", "-r", "__ns:=/team_a",
                    "--params-file", f"{process}.yaml",
                ]  # fmt: skip
            else:  # a container: passes it to every hosted node
                assert command[-2:] == ["--namespace", "/team_a"]
    root = LaunchDescription.from_scenario(RUN_A, tmp_path / "root", placement="per-node")
    assert not any("__ns:=" in arg for arg in root.nodes["agent_1"].argv(Path("p.yaml")))


def test_the_view_and_its_layout_follow_the_namespace_and_the_team() -> None:
    s = load_scenario(RUN_A)
    named = [(topics.namespaced("/team_a", t), kind) for t, kind in step_topics(s)]
    cfg = from_parameters(view_parameters(s, named, namespace="team_a"))
    assert cfg.namespace == "/team_a" and cfg.named("/binform/view/scene") == (
        "/team_a/binform/view/scene"
    )
    assert view_command(Path("v.yaml"), "/team_a")[-4:-2] == ["-r", "__ns:=/team_a"]
    with pytest.raises(ParameterError, match="'namespace'"):
        from_parameters({**view_parameters(s, named), "namespace": "9lives"})

    layout = foxglove_layout(7, "/team_a")
    (three_d,) = [c for k, c in layout["configById"].items() if k.startswith("3D!")]
    assert list(three_d["topics"]) == ["/team_a/binform/view/scene"] + [
        f"/team_a/agent_{i}/odom" for i in range(1, 8)
    ]
    paths = [
        p["value"] for k, c in layout["configById"].items() if "paths" in c for p in c["paths"]
    ]
    assert paths and all(p.startswith("/team_a/") for p in paths)


def test_the_shipped_layout_is_the_layout_of_paper_run_a() -> None:
    shipped = (ROOT / "config" / "foxglove" / "binform_layout.json").read_text()
    assert json.loads(shipped) == foxglove_layout(load_scenario(RUN_A).n)


def test_a_namespaced_bag_replays_on_its_names_and_its_own_clock() -> None:
    pytest.importorskip("rclpy")  # bag play is a ROS tool
    from types import SimpleNamespace

    from binform_sim.tools.bag_play import plan

    def reader(names: list[str]) -> SimpleNamespace:
        connections = [SimpleNamespace(topic=name) for name in names]
        return SimpleNamespace(connections=connections, message_count=0)

    run = ["/team_a/binform/scenario", "/team_a/clock", "/team_a/agent_1/odom"]
    played = plan(reader(run), None, clock=True)
    assert (played.clock_topic, played.namespace, played.synthesize_clock) == (
        "/team_a/clock",
        "/team_a",
        False,  # the recorded one
    )
    assert [c.topic for c in plan(reader(run), None, clock=False).connections] == [
        "/team_a/binform/scenario",
        "/team_a/agent_1/odom",
    ]
    foreign = plan(reader(["/chatter"]), None, clock=True)  # not a binform bag
    assert (foreign.clock_topic, foreign.synthesize_clock) == ("/clock", True)
