"""``binform bag info`` and ``binform bag play`` on a real recorded run and real DDS.

- ``bag info`` reports the counts, duration and types the bag really holds (every message
  counted with rosbags), for a run directory and for its bag directory alike;
- ``bag play --rate 0`` delivers every recorded message of the replayed topics, byte for byte
  and in order, to a plain rclpy subscriber on a fresh domain; /clock advances monotonically;
  the latched scenario arrives transient local;
- ``--rate 2`` takes half the recorded time; ``--loop`` replays again until SIGINT (exit 130);
- a bag without /clock gets a synthesized /clock at the messages' timestamps.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from binform_sim.run.domains import claimed_domain
from support import SpinningNode, background_run, bag_messages, binform, shortened

pytestmark = pytest.mark.integration
STEPS = 1001
PLAYED = {
    "/agent_1/odom": "nav_msgs/msg/Odometry",
    "/edge_1/sign": "geometry_msgs/msg/Vector3Stamped",
    "/agent_2/controller_state": "std_msgs/msg/Float64MultiArray",
    "/clock": "rosgraph_msgs/msg/Clock",
}
LATCHED = {"/binform/scenario": "std_msgs/msg/String"}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A recorded 1 s run of paper run A (1001 steps) on a domain of its own."""
    tmp = tmp_path_factory.mktemp("bag_tools")
    scenario = shortened("a_leader_only", tmp, 1.0)
    out = tmp / "run"
    with claimed_domain() as domain:
        run = background_run(
            scenario,
            out,
            domain,
            "--placement",
            "single",
            "--no-analysis",
            stderr=subprocess.STDOUT,
        )
        try:
            output, _ = run.communicate(timeout=120)
        finally:
            if run.poll() is None:  # stop it; the recorder closes the bag on SIGINT
                run.send_signal(signal.SIGINT)
                run.communicate(timeout=30)
    assert (out / "bag" / "metadata.yaml").is_file(), output
    return out


class Listener(SpinningNode):
    """Plain rclpy raw subscriptions in the test process, spun in a thread."""

    def __init__(self, topics: dict[str, str], latched: dict[str, str] | None = None) -> None:
        from binform_common.ros.message_types import message_class
        from binform_common.ros.qos import LATCHED_QOS, STEP_QOS

        super().__init__("listener")
        self.received: dict[str, list[tuple[float, bytes]]] = {}
        for qos, group in ((STEP_QOS, topics), (LATCHED_QOS, latched or {})):
            for topic, msgtype in group.items():
                self.received[topic] = []
                self.node.create_subscription(
                    message_class(msgtype),
                    topic,
                    lambda data, t=topic: self.received[t].append((time.monotonic(), data)),
                    qos,
                    raw=True,
                )
        self.start()

    def wait_for(self, counts: dict[str, int], timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if all(len(self.received[t]) >= n for t, n in counts.items()):
                return
            time.sleep(0.05)

    def data(self, topic: str) -> list[bytes]:
        return [bytes(d) for _, d in self.received[topic]]


def clock_ns(data: bytes) -> int:
    return int.from_bytes(data[4:8], "little", signed=True) * 10**9 + int.from_bytes(
        data[8:12], "little"
    )


def test_bag_info_reports_what_the_bag_holds(run_dir: Path) -> None:
    real = bag_messages(run_dir / "bag")
    text = binform("bag", "info", str(run_dir)).stdout
    assert binform("bag", "info", str(run_dir / "bag")).stdout == text
    rows = re.findall(
        r"Topic: (\S+) \| Type: (\S+) \| Count: (\d+) \| "
        r"Serialization Format: (\w+)",
        text,
    )
    assert {t: int(n) for t, _, n, _ in rows} == {t: len(v) for t, v in real.items()}
    assert {fmt for *_, fmt in rows} == {"cdr"}
    assert dict((t, ty) for t, ty, _, _ in rows)["/agent_1/odom"] == "nav_msgs/msg/Odometry"
    total = sum(len(v) for v in real.values())
    assert re.search(rf"^Messages: +{total}$", text, re.M), text
    assert re.search(r"^Storage id: +mcap$", text, re.M), text
    stamps = [s for v in real.values() for s, _ in v]
    duration = (max(stamps) - min(stamps)) / 1e9
    assert re.search(rf"^Duration: +{duration:.9f}s$", text, re.M), text
    assert len(real["/clock"]) == STEPS  # a complete 1 s run: 1001 steps
    result = binform("bag", "info", str(run_dir / "logs"), check=False)
    assert result.returncode == 2 and "metadata.yaml" in result.stderr, result.stderr


def test_bag_play_delivers_every_message_in_order(run_dir: Path, ros_domain: int) -> None:
    real = bag_messages(run_dir / "bag")
    listener = Listener(PLAYED, LATCHED)
    try:
        started = time.monotonic()
        result = binform(
            "bag",
            "play",
            str(run_dir),
            "--rate",
            "0",
            "--wait-for-subscribers",
            "--delay",
            "0",
            "--topics",
            *PLAYED,
            *LATCHED,
            timeout=120,
        )
        listener.wait_for({t: len(real[t]) for t in [*PLAYED, *LATCHED]}, timeout=30)
        wall = time.monotonic() - started
    finally:
        listener.close()
    for topic in [*PLAYED, *LATCHED]:
        got, want = listener.data(topic), [d for _, d in real[topic]]
        assert len(got) == len(want), (topic, len(got), len(want))
        assert got == want, f"{topic}: replayed bytes differ from the bag's"
    clock = [clock_ns(d) for d in listener.data("/clock")]
    assert all(b > a for a, b in zip(clock, clock[1:])), "/clock went backwards"
    assert clock == [s for s, _ in real["/clock"]]  # recorded stamps = log times
    played = sum(len(real[t]) for t in [*PLAYED, *LATCHED])
    assert f"played {played} messages on {len(PLAYED) + len(LATCHED)} topics" in result.stderr
    assert wall < 60, wall


def test_bag_play_rate_zero_is_fast_and_rate_two_takes_half_the_time(
    run_dir: Path, ros_domain: int
) -> None:
    # as fast as possible, nobody listening: the whole bag
    result = binform("bag", "play", str(run_dir), "--rate", "0", "--delay", "0", "--quiet")
    total = sum(len(v) for v in bag_messages(run_dir / "bag").values())
    match = re.search(r"played (\d+) messages on \d+ topics of .* in ([\d.]+) s", result.stderr)
    assert match and int(match[1]) == total, result.stderr
    assert total / float(match[2]) > 5000, f"only {total / float(match[2]):.0f} msg/s"

    listener = Listener({"/clock": PLAYED["/clock"]})
    try:
        paced = binform(
            "bag",
            "play",
            str(run_dir),
            "--rate",
            "2",
            "--wait-for-subscribers",
            "--delay",
            "0",
            "--topics",
            "/clock",
            "--quiet",
        )
        listener.wait_for({"/clock": STEPS}, timeout=30)
    finally:
        listener.close()
    assert len(listener.received["/clock"]) == STEPS
    # the player's own clock: a loaded receiver takes what was sent in bursts (0.39 s seen)
    match = re.search(r"played \d+ messages on 1 topics of .* in ([\d.]+) s", paced.stderr)
    assert match, paced.stderr
    assert 0.45 <= float(match[1]) <= 2.0, f"1 s of bag at --rate 2 took {match[1]} s"


def test_bag_play_loops_until_ctrl_c(run_dir: Path, ros_domain: int) -> None:
    listener = Listener({"/clock": PLAYED["/clock"]})
    play = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "binform_sim.cli",
            "bag",
            "play",
            str(run_dir),
            "--loop",
            "--rate",
            "4",
            "--topics",
            "/clock",
            "--wait-for-subscribers",
            "--delay",
            "0",
            "--quiet",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ),
    )
    try:
        listener.wait_for({"/clock": STEPS + 100}, timeout=30)
        play.send_signal(signal.SIGINT)
        _, err = play.communicate(timeout=15)
    finally:
        if play.poll() is None:
            play.kill()
            play.communicate()
        listener.close()
    clock = [clock_ns(d) for d in listener.data("/clock")]
    assert len(clock) >= STEPS + 100, len(clock)
    assert clock[STEPS] == 0 and clock[STEPS - 1] == 1_000_000_000  # the second pass began
    assert play.returncode == 130 and "Traceback" not in err, (play.returncode, err)


def test_bag_without_clock_gets_a_synthesized_one(tmp_path: Path, ros_domain: int) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from binform_common.wire import vector3_stamped

    bag = tmp_path / "probe"
    codec = vector3_stamped("world")
    stamps = [k * 10_000_000 for k in range(50)]  # 0 .. 0.49 s every 10 ms
    sent = [codec.encode(s // 10**9, s % 10**9, (k, -k, 0.5)) for k, s in enumerate(stamps)]
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection(
            "/probe", "geometry_msgs/msg/Vector3Stamped", typestore=get_typestore(Stores.ROS2_JAZZY)
        )
        for stamp, data in zip(stamps, sent):
            writer.write(connection, stamp, data)
    listener = Listener({"/probe": "geometry_msgs/msg/Vector3Stamped", "/clock": PLAYED["/clock"]})
    try:
        result = binform(
            "bag", "play", str(bag), "--rate", "0", "--wait-for-subscribers", "--delay", "0"
        )
        listener.wait_for({"/probe": 50, "/clock": 50}, timeout=10)
    finally:
        listener.close()
    assert listener.data("/probe") == sent
    assert [clock_ns(d) for d in listener.data("/clock")] == stamps
    assert "/clock synthesized" in result.stderr, result.stderr


class RefusingPublisher:
    """A writer whose subscriber's history is full ``refusals`` times, as rmw reports it."""

    topic_name = "/clock"

    def __init__(self, refusals: int) -> None:
        self.refusals, self.sent = refusals, []

    def publish(self, data: bytes) -> None:
        from rclpy._rclpy_pybind11 import RCLError

        if self.refusals > 0:
            self.refusals -= 1
            raise RCLError("Failed to publish: cannot publish data, at rmw_publish.cpp:116")
        self.sent.append(data)


def test_bag_play_waits_for_a_slow_subscriber_and_names_a_stuck_one() -> None:
    """A full subscriber history is waited out (the sample is sent once, when taken); one
    that refuses for the whole patience fails the replay naming the topic; other rmw errors
    are not hidden."""
    from rclpy._rclpy_pybind11 import RCLError

    from binform_sim.tools.bag_play import publish_waiting
    from binform_sim.tools.session import InspectError

    slow = RefusingPublisher(refusals=3)
    publish_waiting(slow, b"m")
    assert slow.sent == [b"m"]
    with pytest.raises(InspectError, match="/clock: a subscriber took no message for 0.2 s"):
        publish_waiting(RefusingPublisher(refusals=10**9), b"m", patience_s=0.2)

    class Broken(RefusingPublisher):
        def publish(self, data: bytes) -> None:
            raise RCLError("publisher's context is invalid")

    with pytest.raises(RCLError, match="context is invalid"):
        publish_waiting(Broken(0), b"m")
