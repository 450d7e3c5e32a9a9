"""The live view (``binform run --view``, ``binform bag play --view``), looked at by a
Foxglove WebSocket client as the Foxglove app would: real nodes in real processes over
Fast DDS, a real foxglove-sdk server, a real WebSocket client, real bags.

Checked: the recorded topics are advertised with their ROS 2 schemas (the bag's own text)
and the scene and formation-error channels; subscribed messages decode (CDR with rosbags,
the scene with protobuf from the advertised descriptor set, the error as JSON) and agree
with the bag; the run with the view equals the reference run and its bag holds every step;
the view stops with the run (exit 0, port released, no process left)."""

from __future__ import annotations

import base64
import json
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

from binform_sensor.quantizer import edge_errors
from binform_sim.bag.reader import read_trajectory
from binform_sim.run.domains import claimed_domain
from binform_sim.run.plan import bag_topics, step_topics
from binform_sim.run.reference import run_reference
from binform_sim.run.summary import read_summary
from binform_sim.scenario import Scenario, load_scenario
from binform_sim.view.client import Sample, sample
from binform_sim.view.config import ERROR_TOPIC, SCENE_TOPIC
from binform_sim.view.scene import TOO_LARGE, TOO_SMALL
from support import background_run, bag_messages, free_port, processes_of, shortened

pytestmark = pytest.mark.integration
STORE = get_typestore(Stores.ROS2_JAZZY)
WATCHED = [SCENE_TOPIC, ERROR_TOPIC, "/clock", "/agent_1/odom", "/edge_1/sign", "/agent_1/force"]


def port_is_free(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) != 0


def bag_schemas(bag: Path) -> dict[str, tuple[str, str, str]]:
    """topic -> (schema name, schema encoding, schema text) of a bag's MCAP file."""
    (path,) = bag.glob("*.mcap")
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    out = {}
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        out[channel.topic] = (schema.name, schema.encoding, schema.data.decode())
    return out


def scene_class(channel: dict[str, Any]) -> Any:
    """The protobuf class of the advertised foxglove.SceneUpdate (schema: base64 of a
    FileDescriptorSet, as the protocol sends binary schemas)."""
    files = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(channel["schema"]))
    pool = descriptor_pool.DescriptorPool()
    for f in files.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(channel["schemaName"]))


@pytest.fixture(scope="module")
def live(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """A 1.5 s run of paper run A with ``--view PORT``, watched by a client while it runs."""
    tmp = tmp_path_factory.mktemp("view")
    scenario_file = shortened("a_leader_only", tmp, duration=1.5)
    out, port = tmp / "run", free_port()
    with claimed_domain() as domain:
        run = background_run(
            scenario_file, out, domain, "--view", str(port), "--placement", "single"
        )
        try:
            seen = sample(f"ws://127.0.0.1:{port}", WATCHED, per_topic=3, timeout=120)
            code = run.wait(timeout=600)
        finally:
            if run.poll() is None:
                run.send_signal(signal.SIGINT)
                run.wait(timeout=60)
    stderr = run.stderr.read() if run.stderr else ""
    return {
        "out": out,
        "port": port,
        "sample": seen,
        "code": code,
        "stderr": stderr,
        "scenario": load_scenario(scenario_file),
    }


def check_advertised(seen: Sample, bag: Path, topics: list[tuple[str, str]]) -> None:
    """Every forwarded topic: cdr with its ros2msg schema, the bag's own text; and the
    scene and formation-error channels."""
    schemas = bag_schemas(bag)
    for topic, msgtype in topics:
        channel = seen.channels[topic]
        assert (channel["encoding"], channel["schemaEncoding"]) == ("cdr", "ros2msg")
        assert channel["schemaName"] == msgtype
        assert (channel["schemaName"], "ros2msg", channel["schema"]) == schemas[topic]
    assert seen.channels[SCENE_TOPIC]["schemaName"] == "foxglove.SceneUpdate"
    assert seen.channels[SCENE_TOPIC]["encoding"] == "protobuf"
    assert seen.channels[ERROR_TOPIC]["encoding"] == "json"
    assert set(seen.channels) == {t for t, _ in topics} | {SCENE_TOPIC, ERROR_TOPIC}


def check_messages(seen: Sample, bag: Path, s: Scenario) -> None:
    """What arrived decodes, and equals what the bag holds at the same stamps."""
    n, m = s.n, s.m
    recorded = bag_messages(bag)
    for topic in ("/clock", "/agent_1/odom", "/edge_1/sign", "/agent_1/force"):
        by_stamp = dict(recorded[topic])
        for log_time, data in seen.messages[topic]:
            assert by_stamp[log_time] == data  # the recorded bytes, at the recorded stamp
    odom = STORE.deserialize_cdr(seen.messages["/agent_1/odom"][-1][1], "nav_msgs/msg/Odometry")
    assert (odom.header.frame_id, odom.child_frame_id) == ("world", "agent_1")
    sign = STORE.deserialize_cdr(
        seen.messages["/edge_1/sign"][-1][1], "geometry_msgs/msg/Vector3Stamped"
    )
    assert {sign.vector.x, sign.vector.y} <= {1.0, -1.0}

    positions = {  # every recorded position of each agent
        i: {
            (o.pose.pose.position.x, o.pose.pose.position.y)
            for o in (
                STORE.deserialize_cdr(d, "nav_msgs/msg/Odometry")
                for _, d in recorded[f"/agent_{i}/odom"]
            )
        }
        for i in range(1, n + 1)
    }
    update = scene_class(seen.channels[SCENE_TOPIC]).FromString(seen.messages[SCENE_TOPIC][-1][1])
    (entity,) = update.entities
    assert entity.frame_id == "world" and entity.id == "formation"
    assert len(entity.spheres) == 2 * n and len(entity.lines) == 3 * m  # agents + ghosts
    for i, sphere in enumerate(entity.spheres[:n], start=1):
        assert (sphere.pose.position.x, sphere.pose.position.y) in positions[i]
    ghost = np.array([[s.pose.position.x, s.pose.position.y] for s in entity.spheres[n:]])
    agents = np.array([[s.pose.position.x, s.pose.position.y] for s in entity.spheres[:n]])
    np.testing.assert_allclose(ghost.mean(axis=0), agents.mean(axis=0), atol=1e-9)
    z_tilde = edge_errors(agents, s.heads, s.tails, s.z_star)
    for k in range(m):  # each axis leg of edge k coloured by sign(z~_k) on that axis
        legs = entity.lines[3 * k + 1]
        colors = [(c.r, c.g, c.b) for c in legs.colors[::2]]
        expected = [TOO_LARGE[:3] if z >= 0 else TOO_SMALL[:3] for z in z_tilde[k]]
        np.testing.assert_allclose(colors, expected, atol=1e-6)

    error = json.loads(seen.messages[ERROR_TOPIC][-1][1])
    assert len(error["z_tilde_norm"]) == len(error["z_tilde"]) == m
    assert error["error"] == pytest.approx(max(error["z_tilde_norm"]))
    assert error["t"] * 1e9 == pytest.approx(seen.messages[ERROR_TOPIC][-1][0], abs=1)
    assert seen.times and max(seen.times) <= recorded["/clock"][-1][0]  # server time: sim time


def test_a_run_with_the_view_serves_it_and_is_unchanged(live: dict[str, Any]) -> None:
    out, s, seen = live["out"], live["scenario"], live["sample"]
    assert live["code"] == 0, live["stderr"]
    assert f"serving ws://127.0.0.1:{live['port']}" in (out / "logs" / "view.log").read_text()
    check_advertised(seen, out / "bag", step_topics(s))
    check_messages(seen, out / "bag", s)

    counts = {t: len(v) for t, v in bag_messages(out / "bag").items()}
    assert counts == {t: (1 if t == "/binform/scenario" else s.steps + 1) for t, _ in bag_topics(s)}
    _, distributed = read_trajectory(out / "bag")
    reference = run_reference(s)
    for field in ("x", "xi", "u", "v_r", "signs"):
        assert np.max(np.abs(getattr(distributed, field) - getattr(reference, field))) <= 1e-9

    summary = read_summary(out)
    assert summary.view == {"url": f"ws://127.0.0.1:{live['port']}", "exit_code": 0}
    assert "view" not in summary.exit_codes  # not a node of the loop
    assert port_is_free(live["port"]) and processes_of(out) == []


def test_bag_play_with_the_view_serves_the_replay(live: dict[str, Any], ros_domain: int) -> None:
    out, s = live["out"], live["scenario"]
    port = free_port()
    play = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "binform_sim.cli",
            "bag",
            "play",
            str(out),
            "--loop",
            "--view",
            str(port),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ),
    )
    try:
        seen = sample(f"ws://127.0.0.1:{port}", WATCHED, per_topic=3, timeout=60)
    finally:
        play.send_signal(signal.SIGINT)
        _, stderr = play.communicate(timeout=60)
    assert play.returncode == 130, stderr
    assert f"live view: ws://127.0.0.1:{port}" in stderr
    check_advertised(seen, out / "bag", step_topics(s))
    check_messages(seen, out / "bag", s)
    assert port_is_free(port)
    assert not [c for c in processes_of(out) if "binform_sim.view.node" in c]


def test_the_view_node_refuses_bad_parameters_by_name(tmp_path: Path, ros_domain: int) -> None:
    params = tmp_path / "view.yaml"
    params.write_text(yaml.safe_dump({"view": {"ros__parameters": {"port": 70000}}}))
    result = subprocess.run(
        [sys.executable, "-m", "binform_sim.view.node", "--ros-args", "--params-file", str(params)],
        capture_output=True,
        text=True,
        timeout=60,
        env=dict(os.environ),
    )
    assert result.returncode == 2
    assert "'port' = 70000" in result.stderr
