"""A message that no node of the run sent, on a run's topic: the run ends naming the topic
and what was wrong with it, integrates nothing of it, and its bag holds none of it."""

from __future__ import annotations

import math
import signal
import time
from pathlib import Path

import numpy as np
import pytest

from binform_common import wire
from binform_sim.run.reference import run_reference
from binform_sim.scenario import load_scenario
from support import (
    ShmWatch,
    SpinningNode,
    background_run,
    bag_messages,
    processes_of,
    shortened,
    steps_done,
    wait_until_stepping,
)

pytestmark = pytest.mark.integration


class Intruder(SpinningNode):
    """An outside rclpy node on the run's domain."""

    def __init__(self) -> None:
        from geometry_msgs.msg import TwistStamped, Vector3Stamped

        super().__init__("intruder")
        self.sign = self.node.create_publisher(Vector3Stamped, "/edge_1/sign", 10)
        self.cmd = self.node.create_publisher(TwistStamped, "/agent_2/cmd_vel", 10)
        self.start()


SIGN = ("/edge_1/sign", 3.0, "/edge_1/sign carried a sign of 3.0 on axis 1")
COMMAND = ("/agent_2/cmd_vel", math.nan, "/agent_2/cmd_vel carried a value of nan")


@pytest.mark.parametrize(
    ("topic", "value", "words", "placement"),
    [
        (*SIGN, "single"),
        (*COMMAND, "single"),
        # every message reaches the recorder over DDS, as per node. Known race, not fixed: in
        # about 1 of 6 runs the recorder took intruder messages stamped past the run's last
        # step before it saw the second publisher (docs/reference/faults.md); run again once.
        pytest.param(*COMMAND, "single+recorder", marks=pytest.mark.flaky(reruns=1)),
        (*SIGN, "per-node"),
    ],
)
def test_a_stray_message_ends_the_run_with_what_was_wrong(
    tmp_path: Path, ros_domain: int, topic: str, value: float, words: str, placement: str
) -> None:
    """The intruder stamps its messages with the steps the run is at (bursts over a window
    around the plant's last progress line), so that one arriving first at its step would be
    recorded by its stamp: in a container the recorder takes a hosted publisher's messages
    from the bus only, and from DDS nothing while a second publisher is matched, so the bag
    holds only the run's own."""
    from geometry_msgs.msg import TwistStamped, Vector3Stamped

    scenario = shortened("a_leader_only", tmp_path, 30.0)
    out = tmp_path / "run"
    with ShmWatch() as shm:
        run = background_run(scenario, out, ros_domain, "--timeout", "5", "--placement", placement)
        wait_until_stepping(out, run)  # past the start-up check (test_domains: a publisher there)
        intruder = Intruder()
        try:
            if topic == "/edge_1/sign":
                message = Vector3Stamped()
                message.vector.x = value
                publisher = intruder.sign
            else:
                message = TwistStamped()
                message.twist.linear.x = value
                publisher = intruder.cmd
            message.header.frame_id = "world"
            deadline = time.monotonic() + 10
            while run.poll() is None and time.monotonic() < deadline:
                near = steps_done(out) or 0
                for k in range(max(0, near - 200), near + 2000):  # dt = 1 ms
                    stamp = message.header.stamp
                    stamp.sec, stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
                    publisher.publish(message)
                time.sleep(0.1)
            _, stderr = run.communicate(timeout=90)
        finally:
            intruder.close()
            left = shm.left_behind()  # the run's participant segments: the launcher's to remove
            # The intruder outlived the run's nodes and kept their port files mapped, so the
            # launcher could not remove them (docs/concepts/lockstep.md, "Shared memory"): this
            # test's, then.
            shm.clean()
    assert run.returncode == 1, stderr
    # Whichever comes first: the bad message refused (what was wrong), or the intruder's
    # publisher found by the stepping nodes' check every 0.5 s (test_domains); either way the
    # topic and its publishers with their GIDs are named and nothing is integrated.
    assert words in stderr or "another run or tool publishes on this run's topics" in stderr
    # A message refused as another participant's is named with its values: the intruder's,
    # or the run's own (any message that arrives while a second publisher is matched).
    for line in stderr.splitlines():
        if ": a message of " in line:
            assert " s, header.frame_id = 'world', " in line, stderr
            assert " = " in line.split("frame_id = 'world', ")[1], stderr
    assert "2 publishers on /" in stderr and "(gid " in stderr, stderr
    assert "Traceback" not in stderr
    assert 'File "' not in stderr and "Error occurred at" not in stderr  # no rclpy frames
    assert processes_of(out) == []
    assert left == []
    # Only the run's own messages: the bag's steps of the topic are the reference run's.
    codec = (
        wire.vector3_stamped("world") if topic == "/edge_1/sign" else wire.twist_stamped("world")
    )
    bag = bag_messages(out / "bag")
    assert len(bag["/clock"]) > 0, "the run recorded nothing"
    # Over DDS a recorder that lags leaves out what it had not written when the intruder
    # came, maybe all of the topic (docs/reference/faults.md): then the prefix is empty.
    values = [codec.decode(raw)[2] for _, raw in bag.get(topic, [])]
    recorded = np.array(values) if values else np.empty((0, 2))
    if placement == "single":
        assert len(recorded) > 0, "the run recorded nothing on the topic"
    steps = len(recorded)
    reference = run_reference(
        load_scenario(shortened("a_leader_only", tmp_path, (steps + 1) * 1e-3))
    )
    own = reference.signs[:steps, 0] if topic == "/edge_1/sign" else reference.v_r[:steps, 1]
    assert np.array_equal(recorded[:, :2], own)


def test_a_publisher_of_another_type_on_a_run_topic_ends_the_run_naming_it(
    tmp_path: Path, ros_domain: int
) -> None:
    """As ``binform topic pub /agent_2/cmd_vel std_msgs/msg/String ...`` during a run: DDS
    matches it with no subscription (another type), but the live graph lists it; the
    stepping nodes' look every 0.5 s finds it: exit 1 naming the publisher and its type."""
    from std_msgs.msg import String

    scenario = shortened("a_leader_only", tmp_path, 60.0)
    out = tmp_path / "run"
    options = ("--no-record", "--placement", "single", "--pace", "0.25")
    with ShmWatch() as shm:
        run = background_run(scenario, out, ros_domain, *options, nice=10)
        wait_until_stepping(out, run)
        intruder = SpinningNode("intruder")
        intruder.node.create_publisher(String, "/agent_2/cmd_vel", 10).publish(String(data="hi"))
        intruder.start()
        try:
            _, stderr = run.communicate(timeout=30)  # found within 0.5 s of its discovery
        finally:
            if run.poll() is None:  # not found: stopped, as a user would
                run.send_signal(signal.SIGINT)
                run.wait(timeout=30)
            intruder.close()
            shm.clean()
    assert run.returncode == 1, stderr
    assert "another run or tool publishes on this run's topics" in stderr, stderr
    assert (
        "1 publisher(s) of another type than the run's geometry_msgs/msg/TwistStamped on "
        "/agent_2/cmd_vel: /intruder (std_msgs/msg/String, gid "
    ) in stderr, stderr
    assert "Traceback" not in stderr
    assert processes_of(out) == []
