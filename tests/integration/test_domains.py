"""Two things on one ROS domain: another binform run, or a foreign publisher of a run's
topics. Refused before anything is written when seen before the start; reported as a
collision (topic, foreign node and GID), never as a protocol error, when seen at start-up;
and a recorder never records a foreign message nor lets foreign traffic delay its stop."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from binform_sim.run.domains import claimed_domain
from support import (
    ShmWatch,
    SpinningNode,
    background_run,
    bag_counts,
    binform,
    cli,
    processes_of,
    run_pids,
    shortened,
    wait_until_stepping,
)

pytestmark = pytest.mark.integration
SINGLE = ("--placement", "single")  # one container: the checks are the host's, not per process
# a run that only has to be alive while it is checked: a quarter of the robots' speed
PACED = (*SINGLE, "--pace", "0.25")


def run_on_a_free_domain(scenario: Path, out: Path) -> subprocess.Popen:
    """``binform run`` without --domain-id: it picks and holds a free domain itself."""
    command = cli("run", str(scenario), "--out", str(out), *PACED)
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def domain_of_run(out: Path) -> int:
    """The ROS_DOMAIN_ID a running run's nodes were started with (the launcher picked it)."""
    for pid in run_pids(out):
        environ = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
        domain = next((v for v in environ if v.startswith(b"ROS_DOMAIN_ID=")), None)
        if domain is not None:
            return int(domain.split(b"=")[1])
    raise AssertionError(f"no process of the run in {out} has a ROS_DOMAIN_ID")


class Intruder(SpinningNode):
    """An outside rclpy node that publishes on ``topic`` of a run."""

    def __init__(self, topic: str, msg_type: type) -> None:
        super().__init__("intruder")
        self.publisher = self.node.create_publisher(msg_type, topic, 10)
        self.start()


def test_a_domain_held_by_another_run_is_refused_before_anything_is_written(tmp_path):
    scenario = shortened("a_leader_only", tmp_path, 30.0)
    first = tmp_path / "first"
    run = run_on_a_free_domain(scenario, first)
    try:
        wait_until_stepping(first, run)
        domain = domain_of_run(first)
        second = tmp_path / "second"
        result = binform(
            "run",
            str(scenario),
            "--out",
            str(second),
            "--domain-id",
            str(domain),
            *SINGLE,
            check=False,
        )
        assert result.returncode == 2, result.stderr
        assert f"ROS_DOMAIN_ID {domain} is in use by another binform run" in result.stderr
        assert f"(pid {run.pid})" in result.stderr
        assert not second.exists()
    finally:
        run.send_signal(signal.SIGINT)
        run.communicate(timeout=60)
    assert run.returncode == 130
    assert processes_of(first) == []


def test_a_domain_whose_topics_are_published_is_refused_before_anything_is_written(
    tmp_path, monkeypatch
):
    from geometry_msgs.msg import Vector3Stamped

    with claimed_domain() as domain:  # a domain no binform run holds; released for the run
        pass
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    with ShmWatch() as shm:
        intruder = Intruder("/edge_1/sign", Vector3Stamped)
        try:
            out = tmp_path / "run"
            scenario = shortened("a_leader_only", tmp_path, 1.0)
            result = binform(
                "run",
                str(scenario),
                "--out",
                str(out),
                "--domain-id",
                str(domain),
                *SINGLE,
                check=False,
            )
        finally:
            intruder.close()
            shm.clean()
    assert result.returncode == 2, result.stderr
    assert f"ROS_DOMAIN_ID {domain} is in use" in result.stderr
    assert "/edge_1/sign by /intruder" in result.stderr
    assert not out.exists()


def test_a_foreign_publisher_at_start_up_is_reported_as_a_collision(tmp_path, ros_domain):
    from geometry_msgs.msg import TwistStamped

    with ShmWatch() as shm:
        intruder = Intruder("/agent_2/cmd_vel", TwistStamped)
        try:
            out = tmp_path / "run"
            scenario = shortened(
                "a_leader_only", tmp_path, 30.0
            )  # found at start-up, or soon after
            result = binform(
                "run",
                str(scenario),
                "--out",
                str(out),
                "--domain-id",
                str(ros_domain),
                *PACED,
                check=False,
            )
        finally:
            intruder.close()
            shm.clean()
    assert result.returncode == 1, result.stderr
    assert "another run or tool publishes on this run's topics" in result.stderr
    assert "2 publishers on /agent_2/cmd_vel" in result.stderr
    assert "(gid " in result.stderr  # the intruder, by name once discovery has named it
    assert "lockstep protocol" not in result.stderr and "Traceback" not in result.stderr
    assert processes_of(out) == []


def test_a_foreign_publisher_joining_a_running_run_is_reported(tmp_path, ros_domain):
    """One that appears after the start-up check (it publishes nothing yet): found within
    FOREIGN_CHECK_S of its discovery, reported the same way."""
    from geometry_msgs.msg import Vector3Stamped

    scenario = shortened("a_leader_only", tmp_path, 60.0)
    out = tmp_path / "run"
    with ShmWatch() as shm:
        run = background_run(scenario, out, ros_domain, "--no-record", *PACED)
        wait_until_stepping(out, run)
        intruder = Intruder("/edge_3/sign", Vector3Stamped)
        try:
            _, stderr = run.communicate(timeout=60)
        finally:
            intruder.close()
            shm.clean()
    assert run.returncode == 1, stderr
    assert "another run or tool publishes on this run's topics" in stderr
    assert "2 publishers on /edge_3/sign" in stderr and "(gid " in stderr, stderr
    assert processes_of(out) == []


def test_the_recorder_records_no_foreign_message_and_stops_in_time(tmp_path, ros_domain):
    """A foreign /clock publisher floods a running run: found within FOREIGN_CHECK_S, the
    run ends naming it (exit 1), within the launcher's grace period whatever arrives, and
    the bag holds none of its messages."""
    from rosgraph_msgs.msg import Clock

    scenario = shortened("a_leader_only", tmp_path, 60.0)
    out = tmp_path / "run"
    with ShmWatch() as shm:
        run = background_run(scenario, out, ros_domain, *PACED)
        wait_until_stepping(out, run)
        intruder = Intruder("/clock", Clock)
        try:
            message = Clock()
            message.clock.sec = 1_000_000
            started = time.monotonic()
            while run.poll() is None and time.monotonic() - started < 60:
                intruder.publisher.publish(message)  # the traffic goes on while it stops
                time.sleep(0.002)
            _, stderr = run.communicate(timeout=30)
            took = time.monotonic() - started
        finally:
            intruder.close()
            shm.clean()
    assert run.returncode == 1, stderr
    assert "2 publishers on /clock" in stderr and "(gid " in stderr, stderr
    assert took < 15.0  # found within 0.5 s, then the launcher's grace period (10 s) at most
    counts = bag_counts(out / "bag")
    steps = [c for t, c in counts.items() if t != "/binform/scenario"]
    assert max(steps) <= min(steps) + 1  # /clock holds no extra (foreign) message
    assert processes_of(out) == []
    assert os.path.isdir(out / "bag")
