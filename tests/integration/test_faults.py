"""Faults during a run, with real node processes: a killed recorder or plant sim, a paused
agent (a full disk: test_full_disk.py). Each ends the way the "what happens when" table
(docs/reference/faults.md) says: the exit code, the message, what the bag holds up to the
fault (equal to the reference run's first steps), and nothing left behind (no process, no
Fast DDS shared-memory file)."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from binform_sim.run.domains import claimed_domain
from binform_sim.run.summary import read_summary
from support import (
    RecordedRun,
    ShmWatch,
    SpinningNode,
    assert_prefix_of_reference,
    background_run,
    bag_counts,
    binform,
    pid_of,
    processes_of,
    run_pids,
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
    # the cause first, at once; then the recovery, which takes a while for a large bag
    cause = stderr.index("error: recorder failed")
    assert cause < stderr.index("recovering") < stderr.index("did not close the bag: recovered")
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
    # what the recovery copies: every message mcap's own stream reader reads, in its order
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    from binform_sim.bag.mcap_salvage import salvage

    mcap = next((out / "bag").glob("*.mcap"))
    expected, channels, schemas = [], {}, {}
    with mcap.open("rb") as stream, contextlib.suppress(Exception):  # to its torn end
        for record in StreamReader(stream, record_size_limit=1 << 31).records:
            if isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, Channel):
                channels[record.id] = (record.topic, schemas.get(record.schema_id))
            elif isinstance(record, Message) and record.channel_id in channels:
                expected.append((*channels[record.channel_id], record.log_time, record.data))
    assert list(salvage(mcap)) == expected and len(expected) > 10_000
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


def two_agents(tmp_path: Path) -> Path:
    """The smallest team (2 agents, 30 s: it is stopped long before its end)."""
    from binform_sim.scenario.generate import GeneratorOptions, generate

    path = tmp_path / "two.yaml"
    path.write_text(yaml.safe_dump(generate(GeneratorOptions(agents=2, dim=2, duration=30.0))))
    return path


def matched(out: Path) -> bool:
    """A start-up point: a process passed its barrier's matching ("matched after")."""
    return any("matched after" in log.read_text() for log in (out / "logs").glob("*.log"))


@pytest.mark.parametrize(
    ("placement", "point", "stop"),
    [
        ("single", "placed", "SIGTERM"),  # before any node process exists
        ("per-node", "spawned", "SIGINT"),  # the interpreters start, import rclpy, mcap
        ("per-node", "discovery", "SIGTERM"),  # nodes on the graph, not all matched
        ("single", "barrier", "SIGINT"),  # matched, waiting for the last node to be ready
    ],
)
def test_a_stop_during_start_up_is_an_interruption(tmp_path, ros_domain, placement, point, stop):
    """Ctrl-C or SIGTERM at any moment of start-up: exit 130, "interrupted during
    start-up" (or after K steps, if the run got past it), no process reported failed, no
    traceback in any log, no bag or a closed one, nothing left behind. Each process starts
    with the stop signals blocked until its host takes them (run/node_process.py)."""
    out = tmp_path / "run"
    looker = SpinningNode("startup_looker") if point == "discovery" else None
    nodes = {"agent_1", "agent_2", "coarse_sensor", "plant_sim", "recorder"}
    reached = {
        "placed": lambda: True,
        "spawned": lambda: len(run_pids(out)) > 1,  # the launcher and a node
        "discovery": lambda: bool(nodes & set(looker.node.get_node_names())),  # type: ignore[union-attr]
        "barrier": lambda: matched(out),
    }[point]
    try:
        with ShmWatch() as shm:
            run = background_run(two_agents(tmp_path), out, ros_domain, "--placement", placement)
            assert run.stderr is not None
            for line in run.stderr:  # the launcher has placed the nodes and starts them now
                if line.startswith("placement:"):
                    break
            deadline = time.monotonic() + 60
            while not reached() and run.poll() is None and time.monotonic() < deadline:
                time.sleep(0.01)
            run.send_signal(getattr(signal, stop))
            stderr = run.communicate(timeout=60)[1]
    finally:
        if looker is not None:
            looker.node.destroy_node()
            looker.context.try_shutdown()
    assert run.returncode == 130, stderr
    assert processes_of(out) == []
    logs = "".join(log.read_text() for log in out.glob("logs/*.log"))
    assert "failed" not in stderr and "Traceback" not in stderr + logs, stderr + logs
    if point != "barrier":  # at the barrier the run may just have begun its steps
        assert "interrupted during start-up" in stderr, stderr
    if "before any node was started" in stderr:  # the launcher had not started one yet
        assert not out.exists()  # what it had written is removed
        return
    assert point != "placed" or "before the first step" in stderr, stderr
    summary = read_summary(out)
    assert summary.interrupted and summary.failed == [], summary
    if (out / "bag").exists():  # closed and readable, cut at one step
        steps = [c for t, c in bag_counts(out / "bag").items() if t != "/binform/scenario"]
        assert max(steps, default=0) <= min(steps, default=0) + 1, steps
    assert (shm.left_behind() if shm.seen else []) == []


def test_a_host_takes_the_stops_that_came_while_its_process_started() -> None:
    """The launcher's stop and then its SIGTERM, both pending while a loop process starts
    (on a busy machine its imports can outlast the stop's 10 s grace): its host, once made,
    takes them as a stop and then as a second one (130), with no traceback."""
    from binform_sim.run.node_process import before_exec

    child = (
        "import os, signal, sys\n"
        "os.kill(os.getpid(), signal.SIGINT); os.kill(os.getpid(), signal.SIGTERM)\n"
        "from binform_common.ros.host import Host\n"
        "try:\n    Host('probe')\nexcept KeyboardInterrupt:\n    sys.exit(130)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", child],
        preexec_fn=before_exec(["agent_1"], "lockstep", guarded=True),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 130 and "Traceback" not in result.stderr, result.stderr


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
    scenario_file = shortened("a_leader_only", tmp_path, duration=1.5)
    out = tmp_path / "run"
    run = background_run(  # paced: at least 3 s of stepping, so it goes on after the pause
        scenario_file, out, ros_domain, "--no-analysis", "--placement", "single+agent_3",
        "--pace", "0.5",
    )  # fmt: skip
    wait_until_stepping(out, run)
    agent = pid_of(out, "agent_3")
    os.kill(agent, signal.SIGSTOP)
    time.sleep(3.0)
    os.kill(agent, signal.SIGCONT)
    _, stderr = run.communicate(timeout=300)
    assert run.returncode == 0, stderr
    waits = [line for line in stderr.splitlines() if "wait(s) over 1 s" in line]
    assert waits, stderr
    assert "agent_3" in waits[0].split("waiting on ")[1] and "agent_3 did not run for" in stderr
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
