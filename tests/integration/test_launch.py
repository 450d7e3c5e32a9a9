"""Launch scripts (launch/) and hand-started nodes (--external), with real processes: each
example script runs; the monitor a script adds prints the formation error while the run
goes; a run whose agent_3 is started by hand from the printed script equals the reference."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from binform_sim.bag.reader import read_trajectory
from binform_sim.run.reference import run_reference
from binform_sim.run.summary import read_summary
from binform_sim.scenario import load_scenario
from support import ROOT, ShmWatch, cli, processes_of, shortened

pytestmark = pytest.mark.integration
LAUNCH = ROOT / "launch"


def script(name: str, scenario: Path, out: Path) -> list[str]:
    """launch/NAME on a test's scenario, the run's nodes in one container, not analysed."""
    options = ("--scenario", str(scenario), "--out", str(out), "--no-analysis")
    return [sys.executable, str(LAUNCH / name), *options, "--placement", "single"]


def assert_equals_reference(out: Path, scenario_file: Path) -> None:
    _, traj = read_trajectory(out / "bag")
    reference = run_reference(load_scenario(scenario_file))
    assert traj.x.shape == reference.x.shape
    assert np.max(np.abs(traj.x - reference.x)) <= 1e-9


def test_the_paper_run_a_script(tmp_path, ros_domain):
    scenario = shortened("a_leader_only", tmp_path, 0.5)
    out = tmp_path / "run"
    result = subprocess.run(
        script("paper_run_a.py", scenario, out),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert read_summary(out).failed == []
    assert_equals_reference(out, scenario)
    assert processes_of(out) == []


def test_a_script_adds_a_monitor_that_prints_the_formation_error(tmp_path, ros_domain):
    scenario = shortened("a_leader_only", tmp_path, 1.0)  # it prints at once, then each second
    out = tmp_path / "run"
    with ShmWatch() as shm:
        result = subprocess.run(
            script("run_a_with_monitor.py", scenario, out),
            capture_output=True,
            text=True,
            timeout=600,
        )
    assert result.returncode == 0, result.stderr
    lines = [
        line
        for line in (out / "logs" / "formation_monitor.log").read_text().splitlines()
        if line.startswith("t = ")
    ]
    assert lines, "the monitor printed nothing"
    errors = [float(line.split("|z~| = ")[1]) for line in lines]
    assert all(np.isfinite(errors))
    summary = read_summary(out)
    assert summary.added_nodes_exit_codes["formation_monitor"] == 0  # stopped by SIGINT
    assert_equals_reference(out, scenario)  # the added node changes nothing of the run
    assert processes_of(out) == []
    assert shm.left_behind() == []


ADDED_NODE_THAT_FAILS = """
import sys
from binform_sim.launch import LaunchDescription, launch

run = LaunchDescription.from_scenario(sys.argv[1], out=sys.argv[2], placement="single",
                                      analyze=False, record=False)
run.add_node("camera", [sys.executable, "-c",
                        "import sys; print('error: no camera'); sys.exit(3)"])
sys.exit(launch(run))
"""


def test_an_added_node_that_ends_before_the_first_step_fails_the_run_naming_it(
    tmp_path, ros_domain
):
    """The first step waits for an added node; one that cannot start ends the run at once
    (not after the start-up timeout, waiting for it), with its own last lines. Its exit 3
    is its own, not binform's "timed out waiting" (also 3)."""
    scenario = shortened("a_leader_only", tmp_path, 0.5)
    out = tmp_path / "run"
    (tmp_path / "launch_it.py").write_text(ADDED_NODE_THAT_FAILS)
    command = [sys.executable, str(tmp_path / "launch_it.py"), str(scenario), str(out)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert result.returncode != 0
    assert "error: camera failed (exit 3)" in result.stderr, result.stderr
    assert "error: no camera" in result.stderr
    assert result.stderr.count(" failed (") == 1  # the loop's nodes only stopped after it
    summary = read_summary(out)
    assert summary.added_nodes_exit_codes == {"camera": 3}
    assert "camera" in summary.failed and summary.steps_done == 0
    assert processes_of(out) == []


@pytest.mark.parametrize("how", ["script", "cli"])
def test_a_node_started_by_hand_joins_and_the_run_is_the_same(tmp_path, ros_domain, how):
    scenario = shortened("a_leader_only", tmp_path, 0.5)
    out = tmp_path / "run"
    if how == "script":
        command = script("run_a_agent_3_by_hand.py", scenario, out)
    else:
        command = cli(
            "run", str(scenario), "--out", str(out), "--domain-id", str(ros_domain),
            "--external", "agent_3", "--placement", "single",  # the others in one container
            "--no-analysis",
        )  # fmt: skip
    run = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    start = out / "params" / "start_agent_3.sh"
    deadline = time.monotonic() + 120
    while not start.is_file() and run.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    assert start.is_file(), "no start script was written"
    time.sleep(2.0)  # the others wait for it meanwhile
    assert run.poll() is None
    agent = subprocess.run(["sh", str(start)], capture_output=True, text=True, timeout=300)
    _, stderr = run.communicate(timeout=300)
    assert run.returncode == 0, stderr
    assert agent.returncode == 0, agent.stdout + agent.stderr
    assert "start agent_3 yourself (the run waits" in stderr and f"sh {start}" in stderr
    summary = read_summary(out)
    assert summary.external == ["agent_3"] and "agent_3" not in summary.placement
    assert_equals_reference(out, scenario)
    assert processes_of(out) == []
