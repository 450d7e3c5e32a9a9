"""Faults during a run, with real node processes: a killed recorder or plant sim, a paused
agent, a full disk. Each ends the way the "what happens when" table
(docs/reference/faults.md) says: the exit code, the message, what the bag holds up to the
fault (equal to the reference run's first steps), and nothing left behind (no process, no
Fast DDS shared-memory file)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from binform_sim.run.domains import claimed_domain
from binform_sim.run.summary import read_summary
from support import (
    RecordedRun,
    ShmWatch,
    assert_prefix_of_reference,
    background_run,
    bag_counts,
    binform,
    pid_of,
    processes_of,
    shortened,
    steps_done,
    wait_until_stepping,
)

pytestmark = pytest.mark.integration


def wait_for_steps(out: Path, steps: int, timeout: float = 60) -> None:
    """Until the plant sim reports at least ``steps`` steps."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if (steps_done(out) or 0) >= steps:
            return
        time.sleep(0.2)
    raise AssertionError(f"fewer than {steps} steps within {timeout:g} s")


@pytest.fixture(scope="module")
def killed_recorder(tmp_path_factory: pytest.TempPathFactory) -> RecordedRun:
    """Paper run A, the recorder in a process of its own (``single+r``), killed with SIGKILL
    once several 1 MiB chunks are written; the launcher recovers the bag and keeps the
    original as bag.damaged."""
    tmp = tmp_path_factory.mktemp("killed_recorder")
    scenario_file = shortened("a_leader_only", tmp, duration=30.0)
    out = tmp / "run"
    with claimed_domain() as domain, ShmWatch() as shm:
        run = background_run(
            scenario_file, out, domain, "--timeout", "3", "--placement", "single+r"
        )
        wait_until_stepping(out, run)
        wait_for_steps(out, 900)  # several 1 MiB chunks written
        os.kill(pid_of(out, "recorder"), signal.SIGKILL)
        stdout, stderr = run.communicate(timeout=90)
    result = subprocess.CompletedProcess(run.args, run.returncode, stdout, stderr)
    return RecordedRun(scenario_file, out, result, shm.left_behind())


def test_a_killed_recorder_leaves_a_bag_that_is_recovered(killed_recorder: RecordedRun):
    out, stderr = killed_recorder.out, killed_recorder.result.stderr
    assert killed_recorder.result.returncode == 1, stderr
    assert "recorder failed (killed by SIGKILL)" in stderr
    assert "the recorder did not close the bag: recovered" in stderr
    summary = read_summary(out)
    assert summary.bag_recovered is True and summary.steps_done_from == "bag"
    steps = assert_prefix_of_reference(out / "bag", killed_recorder.scenario_file)
    assert summary.steps_done == steps > 500
    counts = bag_counts(out / "bag")
    assert min(c for t, c in counts.items() if t != "/binform/scenario") == steps
    assert (out / "bag.damaged").is_dir()  # the original is kept
    assert "Messages:" in binform("bag", "info", str(out)).stdout
    again = binform("bag", "recover", str(out), check=False)
    assert again.returncode == 2 and "closed properly" in again.stderr
    assert processes_of(out) == []
    assert killed_recorder.left_behind == []


def test_bag_recover_by_hand_and_what_bag_info_says_first(
    killed_recorder: RecordedRun, tmp_path: Path
):
    """A bag left unclosed (here: the killed recorder's original, as it is when the launcher
    dies with it and nobody recovers it): bag info and analyze name `binform bag recover`;
    recover rebuilds it."""
    out = tmp_path / "run"
    out.mkdir()
    shutil.copytree(killed_recorder.out / "bag.damaged", out / "bag")
    shutil.copy(killed_recorder.out / "scenario.yaml", out / "scenario.yaml")
    assert not (out / "bag" / "metadata.yaml").exists()
    for command in (("bag", "info"), ("analyze",)):
        result = binform(*command, str(out), check=False)
        assert result.returncode == 2 and "binform bag recover" in result.stderr, result.stderr
    result = binform("bag", "recover", str(out))
    assert "recovered" in result.stdout and "bag.damaged" in result.stdout
    assert assert_prefix_of_reference(out / "bag", killed_recorder.scenario_file) > 500


def test_a_killed_launcher_takes_its_nodes_with_it(tmp_path, ros_domain):
    """SIGKILL of `binform run` itself: its nodes get SIGTERM (PR_SET_PDEATHSIG) and exit.
    (The recorder closes its bag on the way in most runs, not in all: 4 of 20 launchers
    killed at the first progress line left an empty bag.mcap; docs/reference/faults.md.)"""
    scenario_file = shortened("a_leader_only", tmp_path, duration=30.0)
    out = tmp_path / "run"
    with ShmWatch() as shm:
        run = background_run(
            scenario_file, out, ros_domain, "--timeout", "3", "--placement", "single+r"
        )
        wait_until_stepping(out, run)
        run.kill()
        run.communicate(timeout=30)
        deadline = time.monotonic() + 30
        while processes_of(out) and time.monotonic() < deadline:
            time.sleep(0.2)
    assert processes_of(out) == []
    # The launcher was killed: nobody else removes the run's segments. Only this test's: a
    # machine-wide `binform shm clean` would take other tests' files from under them.
    shm.clean()


@pytest.mark.parametrize("node", ["plant_sim", "coarse_sensor"])
def test_a_killed_loop_node_reports_the_steps_the_bag_holds(tmp_path, ros_domain, node):
    scenario_file = shortened("a_leader_only", tmp_path, duration=30.0)
    out = tmp_path / "run"
    with ShmWatch() as shm:
        # the killed node alone in its process, the others in one container
        run = background_run(
            scenario_file, out, ros_domain, "--timeout", "3", "--placement", f"single+{node}"
        )
        wait_until_stepping(out, run)
        wait_for_steps(out, 300)
        os.kill(pid_of(out, node), signal.SIGKILL)
        _, stderr = run.communicate(timeout=90)
    assert run.returncode == 1
    errors = [line for line in stderr.splitlines() if line.startswith("error: ")]
    assert errors[0].startswith(f"error: {node} failed (killed by SIGKILL)"), stderr
    assert all(line.startswith("error: then stopped") for line in errors[1:]), stderr
    summary = read_summary(out)
    steps = assert_prefix_of_reference(out / "bag", scenario_file)
    assert summary.steps_done == steps and summary.steps_done_from == "bag"
    # the recorder's last line: how many topics are short, the fewest named, in one line
    logs = "".join(log.read_text() for log in (out / "logs").glob("*.log"))  # its container's
    short = next(line for line in logs.splitlines() if line.startswith("recorded "))
    assert "topics hold fewer than 30001 steps (the fewest: " in short and len(short) < 400
    assert processes_of(out) == []
    assert shm.left_behind() == []


def test_a_paused_agent_is_named_by_the_stall_note(tmp_path, ros_domain):
    scenario_file = shortened("a_leader_only", tmp_path, duration=1.5)  # goes on after it
    out = tmp_path / "run"
    run = background_run(
        scenario_file, out, ros_domain, "--no-analysis", "--placement", "single+agent_3"
    )
    wait_until_stepping(out, run)
    agent = pid_of(out, "agent_3")
    os.kill(agent, signal.SIGSTOP)
    time.sleep(3.0)
    os.kill(agent, signal.SIGCONT)
    _, stderr = run.communicate(timeout=300)
    assert run.returncode == 0, stderr
    waits = next(line for line in stderr.splitlines() if "wait(s) over 1 s" in line)
    assert "agent_3" in waits.split("waiting on ")[1] and "agent_3 did not run for" in stderr
    summary = read_summary(out)
    assert "agent_3" in summary.stalls_waited_on  # (others too if the machine is loaded)
    assert max(summary.not_running_s["agent_3"]) >= 2.5
    assert max(max(v) for v in summary.stalls_s.values()) >= 1.5
    assert_prefix_of_reference(out / "bag", scenario_file)


def test_an_agent_paused_past_the_timeout_is_named_as_the_cause(tmp_path, ros_domain):
    """Every other node times out waiting on it (it does not fail itself): the error names
    it first, with its log, and the others in one line, each with its own exit code."""
    scenario_file = shortened("a_leader_only", tmp_path, duration=30.0)
    out = tmp_path / "run"
    run = background_run(
        scenario_file, out, ros_domain, "--timeout", "2", "--placement", "single+agent_3"
    )
    wait_until_stepping(out, run)
    agent = pid_of(out, "agent_3")
    os.kill(agent, signal.SIGSTOP)
    try:  # until the others have timed out and their container has exited
        deadline = time.monotonic() + 60
        while len(processes_of(out)) > 2 and time.monotonic() < deadline:  # launcher, agent_3
            time.sleep(0.2)
    finally:
        os.kill(agent, signal.SIGCONT)  # it takes the launcher's stop signal then
    _, stderr = run.communicate(timeout=60)
    assert run.returncode == 1, stderr
    errors = [line for line in stderr.splitlines() if line.startswith("error: ")]
    assert errors[0].startswith("error: the run stalled waiting on agent_3: it stopped"), stderr
    assert errors[1:] == [
        f"error: then stopped (timed out waiting, or by the launcher): container_1 "
        f"({', '.join(summary_nodes(out))}) (exit 3); their logs are in {out}/logs"
    ], stderr
    logs = "".join(log.read_text() for log in (out / "logs").glob("*.log"))
    assert "Traceback" not in stderr + logs
    assert processes_of(out) == []


def summary_nodes(out: Path) -> list[str]:
    """The nodes container_1 of the run in ``out`` hosted (run.json's placement)."""
    return read_summary(out).placement["container_1"]


@pytest.fixture
def small_disk(tmp_path):
    """A 4 MiB tmpfs (root only: mount)."""
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    mount = tmp_path / "disk"
    mount.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(mount)], check=True)
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], check=False)


def test_a_full_disk_ends_the_run_with_one_line_and_a_recoverable_bag(
    tmp_path, ros_domain, small_disk
):
    scenario_file = shortened("a_leader_only", tmp_path, duration=20.0)
    out = small_disk / "run"
    with ShmWatch() as shm:
        result = binform(
            "run",
            str(scenario_file),
            "--out",
            str(out),
            "--domain-id",
            str(ros_domain),
            "--quiet",
            "--timeout",
            "3",
            "--compression",
            "none",
            "--placement",
            "single",
            check=False,
            timeout=300,
        )
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert "No space left on device" in result.stderr
    assert "recorder" in result.stderr  # the cause, also when run.json cannot be written
    if not (out / "bag" / "metadata.yaml").exists():  # the way back, said
        assert f"binform bag recover {out / 'bag'}" in result.stderr, result.stderr
    assert not (out / ".run.json.tmp").exists()
    if (out / "run.json").exists():  # whole, or not at all
        read_summary(out)
    assert processes_of(out) == []
    assert shm.left_behind() == []
    # With room again, the bag is rebuilt up to the last chunk that was written whole.
    subprocess.run(["mount", "-o", "remount,size=64m", str(small_disk)], check=True)
    if not (out / "bag" / "metadata.yaml").exists():
        binform("bag", "recover", str(out))
    assert assert_prefix_of_reference(out / "bag", scenario_file) > 100
