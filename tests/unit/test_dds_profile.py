"""The Fast DDS profile `binform run` gives its nodes (and a container's participant that
ignores its own endpoints), the environment that loads it, and the stall lines the launcher
reads back from the nodes' logs."""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from binform_common import topics
from binform_common.fastdds import (
    IGNORE_LOCAL,
    ignoring_local_endpoints,
    participant_ignoring_local_endpoints,
)
from binform_common.reports import PREFIX, parse_report, report_line
from binform_sim.run.dds_profile import PROFILES_ENV, write_profiles
from binform_sim.run.environment import ros_environment
from binform_sim.run.plan import RunOptions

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
    assert period == 50_000_000  # as docs/concepts/lockstep.md states (Fast DDS's default: 3 s)
    assert nanoseconds(reader.find("p:times/p:heartbeatResponseDelay", NS)) == 0


def test_profile_announces_participants_often(tmp_path: Path) -> None:
    root = ET.parse(write_profiles(tmp_path / "profiles.xml")).getroot()
    participant = root.find("p:participant", NS)
    assert participant is not None and participant.get("is_default_profile") == "true"
    period = nanoseconds(
        participant.find("p:rtps/p:builtin/p:discovery_config/p:leaseAnnouncement", NS)
    )
    assert period == 500_000_000  # as docs/concepts/lockstep.md states (Fast DDS's default: 3 s)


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


def test_reports_are_read_back_by_the_launcher() -> None:
    """A process's reports (binform_common.reports) are one JSON object a line, which the
    launcher tells from every other line: run.json's stalls_s, cpu_s, ... come from these."""
    line = report_line("resumed", seconds=1.97)
    assert parse_report(line) == {"kind": "resumed", "seconds": 1.97}
    assert parse_report("[WARN] [1797148891.6] [agent_1]: stall: resumed after 1.97 s") is None
    assert parse_report("progress 82 20001") is None  # the old free text is not a report
    assert parse_report(PREFIX + "{not json") is None and parse_report(PREFIX + "[1]") is None
    nan = parse_report(report_line("realtime", nodes={"a": {"age": math.nan}}))
    assert nan == {"kind": "realtime", "nodes": {"a": {"age": None}}}  # no NaN in JSON


def test_a_stall_names_the_node_that_stopped_answering() -> None:
    """agent_3 paused: the plant waits for its commands, the sensor for the plant's poses,
    the other agents for the sensor's signs; agent_3 itself reports nothing. The one named
    is the node waited on that was not waiting."""
    from binform_sim.run.plan import publisher_of
    from binform_sim.run.stalls import awaited, stall_causes
    from binform_sim.scenario import load_scenario
    from support import PAPER

    publishers = publisher_of(load_scenario(PAPER / "a_leader_only.yaml"))
    reports = {
        "plant_sim": ["/agent_3/cmd_vel", "/agent_3/force"],
        "coarse_sensor": ["/agent_1/odom", "/agent_2/odom"],
        "agent_5": ["/edge_4/sign", "/agent_5/velocity_error"],
    }
    waits = {node: awaited(waited_for, publishers) for node, waited_for in reports.items()}
    assert waits["plant_sim"] == {"agent_3"}
    assert waits["agent_5"] == {"coarse_sensor", "plant_sim"}
    assert stall_causes(waits) == ["agent_3"]
    assert awaited([], publishers) == set()  # waiting for the wall time (--pace)
    recorder = awaited([topics.RECORDED], publishers)  # the plant's flow control
    assert stall_causes({"plant_sim": recorder}) == ["recorder"]
    assert stall_causes({"a": {"b"}, "b": {"a"}}) == ["a", "b"]  # all waiting: name them all


def properties(root: ET.Element) -> dict[str, str]:
    """name -> value of the default participant profile's properties."""
    default = [p for p in root.findall("p:participant", NS) if p.get("is_default_profile")]
    assert len(default) == 1
    found = default[0].findall("p:rtps/p:propertiesPolicy/p:properties/p:property", NS)
    return {
        p.findtext("p:name", namespaces=NS): p.findtext("p:value", namespaces=NS) for p in found
    }


def test_an_in_process_participant_ignores_its_own_endpoints_and_keeps_the_rest(
    tmp_path: Path,
) -> None:
    """The run's profile gains the property; its discovery and writer settings stay."""
    run_profile = write_profiles(tmp_path / "profiles.xml").read_text()
    root = ET.fromstring(ignoring_local_endpoints(run_profile))
    assert properties(root) == {IGNORE_LOCAL: "true"}
    announcement = root.find(
        "p:participant/p:rtps/p:builtin/p:discovery_config/p:leaseAnnouncement", NS
    )
    assert announcement is not None and nanoseconds(announcement) == 500_000_000
    writer = root.find("p:data_writer/p:times/p:heartbeatPeriod", NS)
    assert writer is not None and nanoseconds(writer) == 50_000_000
    # no profiles file at all, or one whose participant is not the default one
    assert properties(ET.fromstring(ignoring_local_endpoints(None))) == {IGNORE_LOCAL: "true"}
    named = (
        f'<profiles xmlns="{NS["p"]}"><participant profile_name="mine"><rtps><propertiesPolicy>'
        "<properties><property><name>x</name><value>1</value></property></properties>"
        "</propertiesPolicy></rtps></participant></profiles>"
    )
    root = ET.fromstring(ignoring_local_endpoints(named))
    assert properties(root) == {IGNORE_LOCAL: "true"}
    assert len(root.findall("p:participant", NS)) == 2  # the user's stays as it was


def test_the_in_process_profile_lives_only_while_the_participant_is_made(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    own = tmp_path / "mine.xml"
    own.write_text(
        f'<profiles xmlns="{NS["p"]}"><participant profile_name="a" '
        'is_default_profile="true"><rtps><propertiesPolicy><properties><property>'
        "<name>y</name><value>2</value></property></properties></propertiesPolicy>"
        "</rtps></participant></profiles>"
    )
    monkeypatch.setenv(PROFILES_ENV, str(own))
    with participant_ignoring_local_endpoints():
        written = Path(os.environ[PROFILES_ENV])
        assert written != own
        assert properties(ET.parse(written).getroot()) == {"y": "2", IGNORE_LOCAL: "true"}
    assert os.environ[PROFILES_ENV] == str(own) and not written.exists()
    monkeypatch.delenv(PROFILES_ENV)
    with participant_ignoring_local_endpoints():
        written = Path(os.environ[PROFILES_ENV])
    assert PROFILES_ENV not in os.environ and not written.exists()
