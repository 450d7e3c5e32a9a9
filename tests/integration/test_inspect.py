"""``binform topic/node``: the ros2 graph tools, checked against a live distributed run.

One run of paper run A (20 s of sim, alive for every check) on the test's private domain;
each command runs as its own process, as a user would run it:
- ``topic list -t`` shows every topic of the run with its type;
- ``topic echo --once`` prints a plausible Odometry; ``--csv`` a header and consecutive steps;
- ``topic hz /clock`` agrees (20 %) with the step rate this test measures itself with a plain
  rclpy subscription over the same seconds;
- ``topic info -v`` names the endpoints of /agent_3/odom; ``node info /agent_2`` lists exactly
  agent 2's subscriptions (its three edges' signs, its velocity error, /clock) and publications;
- on an empty domain every command fails with exit 1 and a message, bad arguments give 2;
- the run stops on SIGINT and leaves no process.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import yaml

from binform_sim.run.plan import step_topics
from binform_sim.scenario import load_scenario
from support import (
    SpinningNode,
    background_run,
    binform,
    binform_all,
    cli,
    processes_of,
    run_pids,
    shortened,
    wait_until_stepping,
)

pytestmark = pytest.mark.integration
STARTUP_S = 90.0
SETTLE = ("--settle", "3")  # discovery on a loaded 2-core machine can pause for 2 s


class ClockWatch(SpinningNode):
    """A plain rclpy subscription to /clock in the test process: receive times."""

    def __init__(self) -> None:
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        super().__init__("clock_watch")
        self.times: list[float] = []
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE
        )
        self.node.create_subscription(
            Clock, "/clock", lambda _: self.times.append(time.monotonic()), qos, raw=True
        )
        self.start()

    def longest_gap(self, start: float, end: float) -> float:
        stamps = [t for t in self.times if start <= t <= end]
        return max(b - a for a, b in zip(stamps, stamps[1:]))

    def rate(self, start: float, end: float) -> float:
        stamps = [t for t in self.times if start <= t <= end]
        assert len(stamps) > 10, f"only {len(stamps)} /clock messages in the window"
        return (len(stamps) - 1) / (stamps[-1] - stamps[0])


def sections(text: str) -> dict[str, dict[str, str]]:
    """``node info`` output as {section: {topic: type}}."""
    out: dict[str, dict[str, str]] = {}
    current = None
    for line in text.splitlines()[1:]:
        if line.startswith("  ") and not line.startswith("    "):
            current = line.strip().rstrip(":")
            out[current] = {}
        elif line.startswith("    ") and current is not None:
            topic, _, msgtype = line.strip().partition(": ")
            out[current][topic] = msgtype
    return out


def check_topic_list(scenario: Path) -> None:
    listed = {}
    for line in binform("topic", "list", "-t", *SETTLE).stdout.splitlines():
        name, _, types = line.partition(" [")
        listed[name] = types.rstrip("]")
    documented = dict(step_topics(load_scenario(scenario)))
    documented.update(
        {"/binform/ready": "std_msgs/msg/String", "/binform/recorded": "std_msgs/msg/UInt64"}
    )
    wrong = {t: (ty, listed.get(t)) for t, ty in documented.items() if listed.get(t) != ty}
    assert not wrong, f"topic list -t misses or mistypes {wrong}"
    assert len(documented) == 33  # 5 agents x 4 + 4 controller states + 6 edges + 3
    extra = set(listed) - set(documented)
    assert extra == {"/parameter_events"}, f"unexpected topics {extra}"  # rclpy's own


def check_echo() -> None:
    once, csv = binform_all(
        ["topic", "echo", "/agent_1/odom", "--once"],
        ["topic", "echo", "/agent_2/velocity_error", "--csv", "--count", "3"],
    )
    assert once.returncode == 0 and csv.returncode == 0, (once.stderr, csv.stderr)
    text = once.stdout
    assert text.rstrip().endswith("---") and text.count("---") == 1, text
    msg = yaml.safe_load(text.rstrip().removesuffix("---"))
    assert msg["header"]["frame_id"] == "world" and msg["child_frame_id"] == "agent_1"
    stamp = msg["header"]["stamp"]["sec"] + msg["header"]["stamp"]["nanosec"] * 1e-9
    assert 0 <= stamp <= 20 and msg["header"]["stamp"]["nanosec"] % 1_000_000 == 0, stamp
    position = msg["pose"]["pose"]["position"]
    assert all(math.isfinite(position[a]) and abs(position[a]) < 100 for a in "xyz")
    assert position["z"] == 0.0 and msg["pose"]["pose"]["orientation"]["w"] == 1.0
    assert len(msg["pose"]["covariance"]) == 36

    rows = csv.stdout.splitlines()
    assert rows[0] == (
        "header.stamp.sec,header.stamp.nanosec,header.frame_id,vector.x,vector.y,vector.z"
    ), rows[0]
    assert len(rows) == 4, rows
    stamps = [int(r.split(",")[0]) * 10**9 + int(r.split(",")[1]) for r in rows[1:]]
    assert [b - a for a, b in zip(stamps, stamps[1:])] == [1_000_000, 1_000_000], stamps


def check_hz() -> None:
    watch = ClockWatch()
    try:
        time.sleep(2.0)  # the watch's own discovery
        # The run slows down for a moment whenever a participant joins, so both measure
        # the last ~2 s before hz exits: hz through --window, the watch by receive time.
        began = time.monotonic()
        result = binform("topic", "hz", "/clock", "--duration", "6", "--window", "300")
        ended = time.monotonic()
        window_s = 300 / watch.rate(ended - 3.0, ended)
        measured = watch.rate(ended - 0.1 - window_s, ended - 0.1)
        # A participant joining and leaving may slow the run, never stop it: a sample lost
        # meanwhile is repaired at the next heartbeat (50 ms with binform's Fast DDS profile;
        # with Fast DDS's default 3 s this stalled the run for 1-8 s).
        gap = watch.longest_gap(began, ended)
    finally:
        watch.close()
    rates = [
        float(line.split()[-1])
        for line in result.stdout.splitlines()
        if line.startswith("average rate:")
    ]
    assert gap < 2.0, f"/clock stopped for {gap:.2f} s while topic hz ran"
    assert len(rates) >= 3, result.stdout  # periodic output, then the final statistics
    assert "min:" in result.stdout and "std dev:" in result.stdout and "window:" in result.stdout
    assert abs(rates[-1] - measured) <= 0.2 * measured, (rates[-1], measured)


def check_topic_info() -> None:
    plain, verbose = (
        r.stdout
        for r in binform_all(
            # not /agent_1/odom: check_echo subscribes to it meanwhile
            ["topic", "info", "/agent_3/odom", *SETTLE],
            ["topic", "info", "/agent_3/odom", "-v", *SETTLE],
        )
    )
    assert plain.splitlines() == [
        "Type: nav_msgs/msg/Odometry",
        "Publisher count: 1",
        "Subscription count: 2",
    ], plain
    blocks = [b for b in verbose.split("\n\n") if b.startswith("Node name:")]
    kinds = sorted(
        (b.splitlines()[0].split(": ")[1], b.split("Endpoint type: ")[1].split()[0]) for b in blocks
    )
    assert kinds == [
        ("coarse_sensor", "SUBSCRIPTION"),
        ("plant_sim", "PUBLISHER"),
        ("recorder", "SUBSCRIPTION"),
    ], verbose
    assert all("Reliability: RELIABLE" in b and "Durability: VOLATILE" in b for b in blocks)


def check_node_info() -> None:
    listed, info_text = (
        r.stdout
        for r in binform_all(["node", "list", *SETTLE], ["node", "info", "/agent_2", *SETTLE])
    )
    assert listed.split() == [
        "/agent_1",
        "/agent_2",
        "/agent_3",
        "/agent_4",
        "/agent_5",
        "/coarse_sensor",
        "/plant_sim",
        "/recorder",
    ], listed
    info = sections(info_text)
    vector = "geometry_msgs/msg/Vector3Stamped"
    assert info["Subscribers"] == {
        "/edge_1/sign": vector,
        "/edge_2/sign": vector,
        "/edge_3/sign": vector,
        "/agent_2/velocity_error": vector,
        "/clock": "rosgraph_msgs/msg/Clock",
    }, info
    assert info["Publishers"] == {
        "/agent_2/cmd_vel": "geometry_msgs/msg/TwistStamped",
        "/agent_2/force": "geometry_msgs/msg/WrenchStamped",
        "/agent_2/controller_state": "std_msgs/msg/Float64MultiArray",
        "/binform/ready": "std_msgs/msg/String",
        "/parameter_events": "rcl_interfaces/msg/ParameterEvent",
    }, info


def dotted(nested: dict, prefix: str = "") -> list[str]:
    """Parameter names as rclpy declares them from a nested ros__parameters mapping."""
    names = []
    for key, value in nested.items():
        name = f"{prefix}{key}"
        names += dotted(value, f"{name}.") if isinstance(value, dict) else [name]
    return names


def check_params(out: Path) -> None:
    """param dump gives back what the run's parameters file gave the node; get and list in
    ros2's words; a change is refused with the reason, to an independent rclpy client too."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    listed, got, dumped, missing, hosted = binform_all(
        ["param", "list", "/agent_2"],
        ["param", "get", "/agent_2", "dt"],
        ["param", "dump", "/agent_2"],
        ["param", "get", "/agent_2", "no_such_parameter"],
        ["param", "dump", "/agent_1"],  # in the container with the others: served too
    )
    in_container = yaml.safe_load((out / "params" / "agent_1.yaml").read_text())["agent_1"]
    assert yaml.safe_load(hosted.stdout)["/agent_1"]["ros__parameters"] == {
        **in_container["ros__parameters"],
        "start_type_description_service": True,
    }, hosted.stdout + hosted.stderr
    given = yaml.safe_load((out / "params" / "agent_2.yaml").read_text())["agent_2"][
        "ros__parameters"
    ]
    dump = yaml.safe_load(dumped.stdout)
    assert list(dump) == ["/agent_2"], dumped.stdout + dumped.stderr
    served = dump["/agent_2"]["ros__parameters"]
    assert {name: served.get(name) for name in given} == given, dumped.stdout  # as given
    assert set(served) - set(given) == {"start_type_description_service"}  # rclpy's own
    names = [line.strip() for line in listed.stdout.splitlines()]
    assert names == sorted(dotted(served)) and listed.stdout.startswith("  "), names
    assert got.stdout == f"Double value is: {given['dt']}\n", got.stdout
    assert missing.returncode == 1 and "has no parameter no_such_parameter" in missing.stderr

    client = SpinningNode("param_setter")
    setter = client.node.create_client(SetParameters, "/agent_2/set_parameters")
    client.start()
    try:
        assert setter.wait_for_service(timeout_sec=30)
        value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.5)
        request = SetParameters.Request(parameters=[Parameter(name="dt", value=value)])
        future = setter.call_async(request)
        deadline = time.monotonic() + 30
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.05)
        result = future.result().results[0]
    finally:
        client.close()
    assert not result.successful and "reads its parameters once" in result.reason, result
    again = binform("param", "get", "/agent_2", "dt")
    assert again.stdout == got.stdout  # unchanged


def check_processes(out: Path, launcher: int) -> None:
    """The run's processes (binform_sim.run.launcher): each leads a process group of its own
    (a terminal's Ctrl-C reaches only the launcher), in the launcher's session (the run
    weighs one program), as a batch job (lockstep)."""
    nodes = [pid for pid in run_pids(out) if pid != launcher]
    assert len(nodes) == 2, nodes  # agent_2, and a container of all the others
    for pid in nodes:
        assert os.getpgid(pid) == pid and os.getsid(pid) == os.getsid(launcher)
        assert os.sched_getscheduler(pid) == os.SCHED_BATCH


def test_graph_tools_on_a_live_run(tmp_path: Path, ros_domain: int) -> None:
    # paced: alive for 120 s whatever the machine (unpaced, a 20 s one ended after 12 s in
    # CI), at a quarter of the robots' speed instead of a whole core; stopped by SIGINT when
    # the checks are done
    scenario = shortened("a_leader_only", tmp_path, 30.0)
    out = tmp_path / "run"
    log = open(tmp_path / "run.out", "w")  # noqa: SIM115 - closed in finally
    run = background_run(
        scenario,
        out,
        ros_domain,
        "--placement",
        "single+agent_2",  # agent_2 alone: it serves its parameters (check_params)
        "--pace",
        "0.25",
        stdout=log,
        stderr=subprocess.STDOUT,
        nice=10,
    )  # containers: the graph is the same (each node keeps its name and endpoints)
    try:
        wait_until_stepping(out, run, STARTUP_S)
        check_processes(out, run.pid)
        # The graph checks at once (each tool its own process), then hz alone: a participant
        # joining slows the run for a moment, which hz would measure.
        checks = (
            lambda: check_topic_list(scenario),
            check_echo,
            check_topic_info,
            check_node_info,
            lambda: check_params(out),
        )
        with ThreadPoolExecutor(len(checks)) as pool:
            for future in [pool.submit(check) for check in checks]:
                future.result()
        assert run.poll() is None, "the run ended before the checks did: lengthen it"
        check_hz()
        assert run.poll() is None, "the run ended before the checks did: lengthen it"
        run.send_signal(signal.SIGINT)
        assert run.wait(timeout=60) == 130, (tmp_path / "run.out").read_text()
    finally:
        if run.poll() is None:
            run.send_signal(signal.SIGINT)
            try:
                run.wait(timeout=30)
            except subprocess.TimeoutExpired:
                run.kill()
                run.wait()
        log.close()
    deadline = time.monotonic() + 10
    while processes_of(out) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not processes_of(out), processes_of(out)


def test_nothing_to_inspect_and_bad_arguments(ros_domain: int, tmp_path: Path) -> None:
    # Fast DDS logs on standard output (here: a profiles file it cannot parse); a tool keeps
    # that out of its answer, on standard error (tools/streams.py)
    broken = tmp_path / "broken.xml"
    broken.write_text("<profiles><unclosed")
    logged = subprocess.Popen(
        [sys.executable, "-m", "binform_sim.cli", "topic", "list", "--empty-after", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "FASTRTPS_DEFAULT_PROFILES_FILE": str(broken)},
    )
    empty = [
        ["topic", "list"],
        ["node", "list"],
        ["topic", "echo", "/clock", "--once"],
        ["topic", "hz", "/clock"],
        ["topic", "info", "/clock"],
        ["node", "info", "/agent_2"],
        ["param", "get", "/agent_2", "dt", "--timeout", "60"],
        ["param", "list", "/agent_2", "--timeout", "60"],
    ]
    # an empty domain is said after --empty-after (default 3 s), not after --timeout (10 s;
    # 60 s for param, which waited it out): all at once, each a Python start and 1 s
    started = time.monotonic()
    results = binform_all(*([*args, "--empty-after", "1"] for args in empty))
    took = time.monotonic() - started
    assert took < 30.0, f"{took:.1f} s: a command waited for its --timeout"
    for result in results:
        assert result.returncode == 1, (result.args, result.returncode, result.stderr)
        assert (
            f"ROS_DOMAIN_ID {ros_domain}" in result.stderr and "Traceback" not in result.stderr
        ), result.stderr
        said = (
            "not found within 1 s"
            if "info" in result.args and "node" in result.args
            else "no node at all on"
        )
        assert said in result.stderr and "within 1 s" in result.stderr, result.stderr
    out, err = logged.communicate(timeout=60)
    assert logged.returncode == 1 and out == "", out
    assert "XMLPARSER" in err and "no node at all on" in err, err
    bad = [
        ["topic", "pub", "/poke", "std_msgs/msg/String", "{dat: hi}", "--once"],
        ["topic", "pub", "/poke", "geometry_msgs/msg/Vector3", "{x: abc}", "--once"],
        ["topic", "pub", "/poke", "no_msgs/msg/Nothing", "--once"],
        ["topic", "pub", "/poke", "std_msgs/msg/String", "--rate", "0"],
        ["topic", "echo", "not a topic"],
        ["topic", "echo", "/clock", "--count", "0"],
        ["topic", "hz", "/clock", "--window", "0"],
        ["topic", "list", "--timeout", "-1"],
        ["node", "info", "/bad-name"],
        ["topic"],
        ["topic", "list", "--bogus"],
    ]
    for result in binform_all(*bad):
        assert result.returncode == 2, (result.args, result.returncode, result.stderr)
        assert "error" in result.stderr and "Traceback" not in result.stderr, result.stderr


def test_topic_pub_reaches_a_subscriber_and_bag_record_keeps_it(
    ros_domain: int, tmp_path: Path
) -> None:
    """``topic pub --times 3`` waits for a subscriber and a test subscription gets all three,
    as given; ``bag record -e`` records them too, and Ctrl-C ends it with a closed bag."""
    from rosbags.highlevel import AnyReader
    from std_msgs.msg import String

    bag = tmp_path / "poke_bag"
    recorder = subprocess.Popen(
        [*cli("bag", "record", "-e", "^/poke$", "-o", str(bag))],
        stderr=subprocess.PIPE,
        text=True,
    )
    received: list[str] = []
    listener = SpinningNode("listener")
    listener.node.create_subscription(String, "/poke", lambda m: received.append(m.data), 10)
    listener.start()
    try:
        # the recorder subscribes once it sees the publisher: pub waits for both (-w 2)
        result = binform("topic", "pub", "/poke", "std_msgs/msg/String", "{data: hi}",
                         "--times", "3", "--rate", "20", "-w", "2", "--timeout", "60")  # fmt: skip
        deadline = time.monotonic() + 10
        while len(received) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        listener.close()
        recorder.send_signal(signal.SIGINT)
        _, said = recorder.communicate(timeout=30)
    assert received == ["hi", "hi", "hi"], (received, result.stdout)
    assert result.stdout.splitlines()[-1] == "publishing #3: {'data': 'hi'}"
    assert recorder.returncode == 0 and "recorded 3 messages on 1 topics" in said, said
    with AnyReader([bag]) as reader:
        texts = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]
    assert texts == ["hi", "hi", "hi"]
