"""The Fast DDS profile `binform run` gives its nodes, the environment that loads it, and the
stall lines the launcher reads back from the nodes' logs."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from binform_sim.run.dds_profile import PROFILES_ENV, write_profiles
from binform_sim.run.environment import ros_environment
from binform_sim.run.plan import RunOptions
from binform_sim.run.stalls import stall_seconds

NS = {"p": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def nanoseconds(element: ET.Element) -> int:
    return int(element.findtext("p:sec", namespaces=NS)) * 10**9 + int(
        element.findtext("p:nanosec", namespaces=NS)
    )


def test_profile_sets_a_short_heartbeat_on_every_writer(tmp_path: Path) -> None:
    root = ET.parse(write_profiles(tmp_path / "profiles.xml")).getroot()
    writer = root.find("p:data_writer", NS)
    reader = root.find("p:data_reader", NS)
    assert writer is not None and reader is not None
    assert writer.get("is_default_profile") == "true" == reader.get("is_default_profile")
    period = nanoseconds(writer.find("p:times/p:heartbeatPeriod", NS))
    assert period == 50_000_000  # as README states (Fast DDS's default: 3 s)
    assert nanoseconds(reader.find("p:times/p:heartbeatResponseDelay", NS)) == 0


def test_profile_announces_participants_often(tmp_path: Path) -> None:
    root = ET.parse(write_profiles(tmp_path / "profiles.xml")).getroot()
    participant = root.find("p:participant", NS)
    assert participant is not None and participant.get("is_default_profile") == "true"
    period = nanoseconds(
        participant.find("p:rtps/p:builtin/p:discovery_config/p:leaseAnnouncement", NS)
    )
    assert period == 500_000_000  # as README states (Fast DDS's default: 3 s)


def test_nodes_load_the_profile_unless_the_user_has_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    profiles = tmp_path / "profiles.xml"
    monkeypatch.delenv(PROFILES_ENV, raising=False)
    env = ros_environment(7, RunOptions(out=tmp_path), profiles)
    assert env[PROFILES_ENV] == str(profiles) and env["ROS_DOMAIN_ID"] == "7"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    monkeypatch.setenv(PROFILES_ENV, "/home/me/my_profiles.xml")
    assert (
        ros_environment(7, RunOptions(out=tmp_path), profiles)[PROFILES_ENV]
        == "/home/me/my_profiles.xml"
    )


def test_stall_lines_are_read_back_by_the_launcher() -> None:
    """The lockstep node's stall log line (binform_common.ros.lockstep) and the launcher's parser
    agree: run.json's stalls_s is built from these."""
    assert stall_seconds("[WARN] [1797148891.6] [agent_1]: stall: resumed after 1.97 s") == 1.97
    assert (
        stall_seconds(
            "[WARN] [1797148890.6] [agent_1]: stall: no progress for 1 s, "
            "waiting for step 109: /edge_1/sign"
        )
        is None
    )
    assert stall_seconds("progress 82 20001") is None


def test_a_stall_names_the_node_that_stopped_answering() -> None:
    """agent_3 paused: the plant waits for its commands, the sensor for the plant's poses,
    the other agents for the sensor's signs; agent_3 itself logs nothing. The one named is
    the node waited on that was not waiting."""
    from binform_sim.run.plan import publisher_of
    from binform_sim.run.stalls import awaited, stall_causes
    from binform_sim.scenario import load_scenario
    from conftest import PAPER

    publishers = publisher_of(load_scenario(PAPER / "a_leader_only.yaml"))
    lines = {
        "plant_sim": "[WARN] [1.0] [plant_sim]: stall: no progress for 1 s, waiting for "
        "commands of step 812: /agent_3/cmd_vel, /agent_3/force",
        "coarse_sensor": "[WARN] [1.0] [coarse_sensor]: stall: no progress for 1 s, waiting "
        "for step 813: /agent_1/odom, /agent_2/odom",
        "agent_5": "[WARN] [1.1] [agent_5]: stall: no progress for 1 s, waiting for step "
        "813: /edge_4/sign, /agent_5/velocity_error",
    }
    waits = {node: awaited(line, publishers) for node, line in lines.items()}
    assert waits["plant_sim"] == {"agent_3"}
    assert waits["agent_5"] == {"coarse_sensor", "plant_sim"}
    assert stall_causes(waits) == ["agent_3"]
    assert awaited("stall: resumed after 2.00 s", publishers) == set()
    recorder = "stall: no progress for 1 s, waiting for the recorder (at step 10) to catch up"
    assert stall_causes({"plant_sim": awaited(recorder, publishers)}) == ["recorder"]
    assert stall_causes({"a": {"b"}, "b": {"a"}}) == ["a", "b"]  # all waiting: name them all
