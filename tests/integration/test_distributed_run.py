"""The distributed run: real node processes over Fast DDS, a real MCAP bag.

- It equals the centralized reference run of the same scenario (<= 1e-9 on every pose of
  every step), and its bag holds every step of every topic.
- On the live graph each agent subscribes to exactly its own edges' signs, its own velocity
  error and /clock; a plain rclpy subscriber reads the standard message types.
- It leaves no process and no Fast DDS shared-memory file behind, on success, on Ctrl-C and
  when a node dies.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from binform_common.ros.host import IN_PROCESS_LINE
from binform_sim.analysis.metrics import compute_metrics
from binform_sim.bag.reader import read_trajectory
from binform_sim.run.plan import bag_topics, step_topics
from binform_sim.run.reference import run_reference
from binform_sim.run.summary import read_summary
from binform_sim.scenario import load_scenario
from support import (
    RecordedRun,
    ShmWatch,
    SpinningNode,
    background_run,
    bag_counts,
    bag_messages,
    binform,
    binform_all,
    pid_of,
    processes_of,
    record_run,
    shortened,
    wait_until_stepping,
)

pytestmark = [pytest.mark.integration, pytest.mark.xdist_group("paper_run_d")]


def run_of(name: str, tmp_path: Path, *options: str, cubic: bool = False) -> RecordedRun:
    """A 0.4 s distributed run of paper run ``name`` (not analysed: these tests read its bag)."""
    scenario_file = shortened(name, tmp_path, duration=0.4)
    if cubic:  # the cubic family (RK4) instead of the linear one (exact map)
        doc = yaml.safe_load(scenario_file.read_text())
        doc["plant"] = {**doc["plant"], "model": "cubic", "c": 5}
        scenario_file.write_text(yaml.safe_dump(doc))
    return record_run(scenario_file, tmp_path / "run", "--no-analysis", *options)


def check_run_equals_reference(run: RecordedRun) -> dict[str, list[str]]:
    """The run's bag holds every step of every topic and equals the reference run; nothing
    is left behind. Returns its placement."""
    scenario = load_scenario(run.scenario_file)
    steps = scenario.steps + 1

    counts = bag_counts(run.out / "bag")
    expected = {
        topic: (1 if topic == "/binform/scenario" else steps) for topic, _ in bag_topics(scenario)
    }
    assert counts == expected

    _, distributed = read_trajectory(run.out / "bag")
    reference = run_reference(scenario)
    assert distributed.x.shape == reference.x.shape == (steps, scenario.n, scenario.p)
    for field in ("x", "xi", "u", "v_r", "signs"):
        assert np.max(np.abs(getattr(distributed, field) - getattr(reference, field))) <= 1e-9
    for field in ("eta", "theta", "xi_hat"):
        a, b = getattr(distributed, field), getattr(reference, field)
        assert np.array_equal(np.isnan(a), np.isnan(b))
        assert np.nanmax(np.abs(a - b), initial=0.0) <= 1e-9
    # metrics of what the bag carries: the reference's to the last digit (v*, w^d and d are
    # recomputed by the reader, so their metrics agree to rounding only)
    ours, theirs = compute_metrics(distributed), compute_metrics(reference)
    for key in ("tail_start", "formation_error", "xi", "communication", "sign_switches"):
        assert ours[key] == theirs[key], key

    summary = read_summary(run.out)
    assert summary.steps_per_s is not None and summary.steps_per_s > 0 and summary.failed == []
    assert processes_of(run.out) == []
    assert run.left_behind == []
    return summary.placement


def test_distributed_run_equals_reference_and_loses_nothing(paper_run_d: RecordedRun):
    """Paper run D with every node in its own process (the run the bag tests read too)."""
    placement = check_run_equals_reference(paper_run_d)
    assert all(hosted == [process] for process, hosted in placement.items())  # per node
    metrics = json.loads((paper_run_d.out / "metrics.json").read_text())  # analysed
    assert metrics["run"]["steps_per_s"] > 0 and metrics["run"]["failed"] == []
    analysis_s = read_summary(paper_run_d.out).analysis_s
    assert analysis_s is not None and analysis_s > 0


ALL_NODES = sorted([f"agent_{i}" for i in range(1, 6)] + ["coarse_sensor", "plant_sim", "recorder"])


def in_process_deliveries(run: RecordedRun) -> list[int]:
    """What each container of the run said it handed over in-process, from its log."""
    return [
        int(line.split(IN_PROCESS_LINE)[1].split()[0])
        for log in sorted((run.out / "logs").glob("container_*.log"))
        for line in log.read_text().splitlines()
        if IN_PROCESS_LINE in line
    ]


def test_in_process_delivery_changes_no_byte_and_reaches_outside_subscribers_once(tmp_path):
    """Paper run A in one container: every message between its nodes in-process, the
    recorder with all of them; the loop in-process with the recorder in its own process
    (an outside subscriber: DDS brings it every message exactly once); and everything over
    DDS (--no-in-process). The three bags hold the same bytes, equal to the reference run."""
    runs = {}
    for k, options in enumerate(
        [
            ("--placement", "single"),
            ("--placement", "1+r"),
            ("--placement", "single", "--no-in-process"),
        ]
    ):
        (tmp_path / str(k)).mkdir()
        runs[options] = run_of("a_leader_only", tmp_path / str(k), *options)
    bags = []
    for options, run in runs.items():
        placed = check_run_equals_reference(run)
        hosted = sorted(n for nodes in placed.values() for n in nodes)
        assert hosted == ALL_NODES and len(placed) == (2 if "1+r" in options else 1), placed
        logs = " ".join(log.read_text() for log in (run.out / "logs").glob("*.log"))
        assert "not recorded" not in logs  # no duplicate and no foreign message arrived
        bags.append(bag_messages(run.out / "bag"))
    assert bags[0] == bags[1] == bags[2]
    scenario = load_scenario(runs[("--placement", "single")].scenario_file)
    recorded = len(step_topics(scenario)) * (scenario.steps + 1)
    all_in_one, recorder_apart, over_dds = (in_process_deliveries(r) for r in runs.values())
    assert len(all_in_one) == len(recorder_apart) == 1 and over_dds == []  # one container
    # in one process with the loop the recorder takes every step in-process, else none
    assert all_in_one[0] - recorder_apart[0] >= recorded > 0
    assert recorder_apart[0] > 0  # the loop itself


@pytest.mark.parametrize(
    ("name", "placement", "processes", "cubic", "pace"),
    [
        ("b_case1_constant_disturbance", "single", 1, False, None),
        ("c_case2_harmonic_tree", "single", 1, False, "0.5"),
        ("d_sec5_observer", "2", 2, False, None),
        ("d_sec5_observer", "single", 1, True, None),
    ],
)
def test_grouped_runs_equal_reference(name, placement, processes, cubic, pace, tmp_path):
    """Nodes hosted together in component containers: the same run, bit for bit (each of
    the paper's other runs, with the paper's linear plants and with cubic ones; one paced
    with --pace, no faster than half the speed of the robots)."""
    options = ("--placement", placement, *(("--pace", pace) if pace else ()))
    run = run_of(name, tmp_path, *options, cubic=cubic)
    placed = check_run_equals_reference(run)
    assert len(placed) == processes and all(p.startswith("container_") for p in placed)
    assert sorted(n for hosted in placed.values() for n in hosted) == ALL_NODES
    if pace:
        summary = read_summary(run.out)
        scenario = load_scenario(run.scenario_file)
        assert summary.pace == float(pace) and summary.plant_wall_s is not None
        assert summary.plant_wall_s >= scenario.duration / float(pace)


def _graph_probe(domain: int, seconds: float) -> dict:
    """In a separate process: an ordinary rclpy node (not project code) reads the live graph
    and subscribes with standard message types."""
    code = r"""
import json, sys, time
import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from geometry_msgs.msg import Vector3Stamped, TwistStamped
from nav_msgs.msg import Odometry
rclpy.init()
node = Node("graph_probe")
qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                 history=HistoryPolicy.KEEP_LAST)
got = {}
def keep(topic):
    def cb(msg):
        got.setdefault(topic, {"type": type(msg).__name__, "frame": msg.header.frame_id,
                               "n": 0})
        got[topic]["n"] += 1
        if topic == "/edge_1/sign":
            got[topic]["values"] = sorted({msg.vector.x, msg.vector.y, msg.vector.z})
    return cb
node.create_subscription(Vector3Stamped, "/edge_1/sign", keep("/edge_1/sign"), qos)
node.create_subscription(Odometry, "/agent_1/odom", keep("/agent_1/odom"), qos)
node.create_subscription(TwistStamped, "/agent_2/cmd_vel", keep("/agent_2/cmd_vel"), qos)
EXPECTED_NODES = {f"agent_{i}" for i in range(1, 6)} | {"coarse_sensor", "recorder"}
deadline = time.monotonic() + float(sys.argv[1])
graph, stable_since = {}, time.monotonic()
while time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.1)
    names = set(node.get_node_names())
    # every node of the run discovered (a participant's announcement can come seconds late
    # on a loaded machine), and messages seen on each probed topic
    if names >= EXPECTED_NODES and len(got) == 3:
        before = dict(graph)
        for i in range(1, 6):
            subs = node.get_subscriber_names_and_types_by_node(f"agent_{i}", "/")
            pubs = node.get_publisher_names_and_types_by_node(f"agent_{i}", "/")
            graph[f"agent_{i}"] = {"subscribes": sorted(t for t, _ in subs),
                                   "publishes": sorted(t for t, _ in pubs)}
        graph["odom_subscribers"] = sorted(
            i.node_name for i in node.get_subscriptions_info_by_topic("/agent_1/odom")
            if i.node_name != "graph_probe")
        if graph != before:  # discovery still adds endpoints or names nodes
            stable_since = time.monotonic()
    if graph and "_NODE_NAME_UNKNOWN_" not in str(graph) and all(
            v["n"] > 20 for v in got.values()) and time.monotonic() - stable_since > 1.0:
        break
print(json.dumps({"graph": graph, "got": got}))
node.destroy_node(); rclpy.shutdown()
"""
    result = subprocess.run(
        [sys.executable, "-c", code, str(seconds)],
        capture_output=True,
        text=True,
        timeout=seconds + 60,
        env=dict(os.environ),
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("placement", ["per-node", "single"])
def test_information_boundary_on_the_live_graph(placement, tmp_path, ros_domain):
    """Each agent subscribes to its own edges' signs, velocity error and /clock only, whether
    it runs in its own process or shares a container with every other node."""
    scenario_file = shortened("d_sec5_observer", tmp_path, duration=10.0)
    out = tmp_path / "run"
    # paced (10 s take 200 s): alive while the probe looks, at a fraction of a core
    options = ("--placement", placement, "--pace", "0.05")
    run = background_run(scenario_file, out, ros_domain, *options, nice=10)
    try:
        probe = _graph_probe(ros_domain, seconds=40.0)
    finally:
        run.send_signal(signal.SIGINT)
        run.communicate(timeout=60)
    graph, got = probe["graph"], probe["got"]
    scenario = load_scenario(scenario_file)
    for i in range(1, 6):
        own_edges = scenario.agent_config(i).edges
        expected = sorted(
            [f"/edge_{k}/sign" for k in own_edges] + [f"/agent_{i}/velocity_error", "/clock"]
        )
        assert graph[f"agent_{i}"]["subscribes"] == expected
        assert f"/agent_{i}/cmd_vel" in graph[f"agent_{i}"]["publishes"]
        assert f"/agent_{i}/force" in graph[f"agent_{i}"]["publishes"]
        endpoints = graph[f"agent_{i}"]["subscribes"] + graph[f"agent_{i}"]["publishes"]
        assert not any(
            t.startswith("/agent_") and not t.startswith(f"/agent_{i}/") for t in endpoints
        )
    assert graph["odom_subscribers"] == ["coarse_sensor", "recorder"]
    assert got["/edge_1/sign"]["type"] == "Vector3Stamped"
    assert set(got["/edge_1/sign"]["values"]) <= {-1.0, 0.0, 1.0}  # z is 0 in the plane
    assert got["/agent_1/odom"]["type"] == "Odometry" and got["/agent_1/odom"]["frame"] == "world"
    assert got["/agent_2/cmd_vel"]["type"] == "TwistStamped"
    assert processes_of(out) == []


@pytest.mark.parametrize(("placement", "stop"), [("per-node", "SIGINT"), ("single", "SIGTERM")])
def test_ctrl_c_stops_everything_and_keeps_a_readable_bag(tmp_path, ros_domain, placement, stop):
    """Ctrl-C (or SIGTERM) to `binform run`: every node stops within a few seconds, also
    nodes that share a container and keep each other busy."""
    scenario_file = shortened("a_leader_only", tmp_path, duration=30.0)
    out = tmp_path / "run"
    options = ("--transport", "shm", "--placement", placement)
    with ShmWatch() as shm:
        run = background_run(scenario_file, out, ros_domain, *options)
        wait_until_stepping(out, run)
        time.sleep(1.0)
        run.send_signal(getattr(signal, stop))
        stopped = time.monotonic()
        _, stderr = run.communicate(timeout=60)
        took = time.monotonic() - stopped
    assert run.returncode == 130, stderr
    assert took < 8.0, f"{took:.1f} s to stop"  # well inside the launcher's 10 s grace
    assert "interrupted after" in stderr and "closed and readable" in stderr
    counts = bag_counts(out / "bag")
    steps = [c for t, c in counts.items() if t != "/binform/scenario"]
    assert 0 < min(steps) <= max(steps) <= min(steps) + 1 < 30001  # a clean cut at one step
    _, traj = read_trajectory(out / "bag")
    assert traj.x.shape[0] == min(steps)
    assert processes_of(out) == []
    assert shm.left_behind() == []


def test_a_dead_agent_fails_the_run_naming_it(tmp_path, ros_domain):
    scenario_file = shortened("a_leader_only", tmp_path, duration=30.0)
    out = tmp_path / "run"
    with ShmWatch() as shm:
        run = background_run(
            scenario_file, out, ros_domain, "--timeout", "3", "--placement", "single+agent_3"
        )
        wait_until_stepping(out, run)
        time.sleep(0.3)  # the agent's segments seen mapped
        os.kill(pid_of(out, "agent_3"), signal.SIGKILL)
        _, stderr = run.communicate(timeout=90)
    assert run.returncode == 1
    assert "agent_3" in stderr
    summary = read_summary(out)
    assert "agent_3" in summary.failed or "plant_sim" in summary.failed
    assert (out / "bag" / "metadata.yaml").is_file()  # the recorder still closed its bag
    assert processes_of(out) == []
    assert shm.left_behind() == []  # the killed agent's segment was removed by the launcher


def test_invalid_scenario_starts_nothing(tmp_path, ros_domain):
    doc = yaml.safe_load(Path(shortened("a_leader_only", tmp_path, 1.0)).read_text())
    doc["graph"]["edges"] = [[2, 1], [3, 2]]  # agents 4 and 5 cut off
    doc["formation"]["z_star"] = doc["formation"]["z_star"][:2]
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(doc))
    result = binform(
        "run", str(bad), "--out", str(tmp_path / "run"), "--domain-id", str(ros_domain), check=False
    )
    assert result.returncode == 2 and "not connected" in result.stderr
    assert not (tmp_path / "run").exists()


def test_bag_reads_with_independent_readers(paper_run_d: RecordedRun):
    """The mcap package with mcap-ros2-support decodes every topic; rosbags' AnyReader
    deserializes every message; the schemas are ros2msg."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    out = paper_run_d.out
    expected = bag_counts(out / "bag")
    (mcap_file,) = (out / "bag").glob("*.mcap")
    decoded: dict[str, int] = {}
    with open(mcap_file, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        encodings = {s.encoding for s in reader.get_summary().schemas.values()}
        for _, channel, _, message in reader.iter_decoded_messages():
            decoded[channel.topic] = decoded.get(channel.topic, 0) + 1
            if channel.topic == "/agent_1/odom":
                assert message.header.frame_id == "world"
    assert encodings == {"ros2msg"}
    assert decoded == expected
    read: dict[str, int] = {}
    with AnyReader([out / "bag"]) as reader:
        for connection, _, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            read[connection.topic] = read.get(connection.topic, 0) + 1
            if connection.topic == "/edge_1/sign":
                assert {msg.vector.x, msg.vector.y} <= {-1.0, 1.0}
    assert read == expected


def container_parameters(out: Path, node: str, given: dict) -> None:
    """The parameters of ``node``, hosted in a container of more than SERVED_UP_TO nodes
    (which serve none of their own): served by the container's node under the node's name,
    to ``binform param`` asking for the node and to an independent rclpy client asking the
    container (``ros2 param get /container_1 agent_7.dt``)."""
    from rcl_interfaces.srv import GetParameters

    got, dumped = binform_all(["param", "get", f"/{node}", "dt"], ["param", "dump", f"/{node}"])
    assert got.stdout == f"Double value is: {given['dt']}\n", got.stdout + got.stderr
    served = yaml.safe_load(dumped.stdout)[f"/{node}"]["ros__parameters"]
    assert {name: served.get(name) for name in given} == given  # every value as given
    client = SpinningNode("param_client")
    getter = client.node.create_client(GetParameters, "/container_1/get_parameters")
    client.start()
    try:
        assert getter.wait_for_service(timeout_sec=30)
        future = getter.call_async(GetParameters.Request(names=[f"{node}.dt", f"{node}.agent"]))
        deadline = time.monotonic() + 30
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.05)
        dt, agent = future.result().values
    finally:
        client.close()
    assert (dt.double_value, agent.integer_value) == (given["dt"], given["agent"])


def test_a_large_team_is_grouped_by_default_and_equals_reference(tmp_path, ros_domain):
    """Beyond AUTO_PER_NODE_MAX agents the default command hosts the nodes in containers,
    says so, and the run is the reference run bit for bit. 31 agents, one started by hand
    (--external): while the run waits for it, the container of 33 nodes serves their
    parameters (container_parameters)."""
    scenario_file = tmp_path / "team.yaml"
    binform(
        "scenario", "generate", "--agents", "31", "--dim", "3", "--graph", "random",
        "--seed", "4", "--duration", "0.3", "--out", str(scenario_file),
    )  # fmt: skip
    out = tmp_path / "run"
    run = background_run(scenario_file, out, ros_domain, "--no-analysis", "--external", "agent_31")
    try:
        start = out / "params" / "start_agent_31.sh"
        deadline = time.monotonic() + 120
        while not start.is_file() and run.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        given = yaml.safe_load((out / "params" / "agent_7.yaml").read_text())["agent_7"]
        container_parameters(out, "agent_7", given["ros__parameters"])
        assert run.poll() is None  # still waiting for agent_31
        agent = subprocess.run(["sh", str(start)], capture_output=True, text=True, timeout=300)
        _, stderr = run.communicate(timeout=300)
    finally:
        if run.poll() is None:
            run.send_signal(signal.SIGINT)
            run.communicate(timeout=60)
    assert run.returncode == 0 and agent.returncode == 0, stderr + agent.stderr
    assert "in 1 component container (auto: more than 10 agents" in stderr
    scenario = load_scenario(scenario_file)
    _, distributed = read_trajectory(out / "bag")
    reference = run_reference(scenario)
    for field in ("x", "xi", "u", "v_r", "signs"):
        assert np.array_equal(getattr(distributed, field), getattr(reference, field))
    summary = read_summary(out)
    assert len(summary.placement) == 1 and summary.startup_s is not None and summary.startup_s > 0
    assert summary.placement["container_1"] and "agent_31" not in summary.placement
    assert "analysis_s" not in json.loads((out / "run.json").read_text())  # --no-analysis
    assert summary.analysis_s is None and not (out / "metrics.json").exists()
    assert processes_of(out) == []
