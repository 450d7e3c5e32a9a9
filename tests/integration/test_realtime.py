"""Realtime mode: every node on its own timer, real processes over Fast DDS, a real bag.

- Paper run A converges to a band derived from the control rate and the measured ages at
  use: the lockstep band per second of hold (kappa, from the reference run at dt = T_c) times
  the effective hold h_eff = T_c + 2 (a_o + a_s + a_c) the run measured
  (binform_sim.analysis.realtime), with a factor 1.5 for a loaded machine.
- An agent killed mid-run and started again by hand from its parameters file rejoins: the
  plant held its last commands meanwhile (counted as stale), the run goes on, and the
  formation recovers to the same kind of band.
- Nothing is left behind: no process, no Fast DDS shared-memory file that no live process
  maps (other runs on the machine keep theirs).

Kept lean for a 2-core machine shared with others: config/realtime/a_leader_only.yaml,
real-time factor 0.5 (a wall-clock delay counts half in simulated time), 10 s simulated
(12 s for the restart, which needs time to recover: killed at 2 s, back by about 3 s, its tail
at 0.28 of the peak after the restart in a quiet run, 0.5 is asserted). Seen on 2026-12-18:
convergence tail 0.69 against a tolerance of 2.9 (h_eff 46 ms).
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from binform_common.reports import parse_report
from binform_sim.analysis.metrics import formation_error, tail_start
from binform_sim.analysis.realtime import effective_hold_s, mean_ages
from binform_sim.bag.reader import read_raw, read_trajectory
from binform_sim.run.environment import ros_environment
from binform_sim.run.node_process import REALTIME_NICENESS
from binform_sim.run.plan import RunOptions
from binform_sim.run.reference import run_reference
from binform_sim.run.summary import read_summary
from binform_sim.scenario import load_scenario
from support import ROOT, ShmWatch, background_run, binform, processes_of, steps_done

pytestmark = pytest.mark.integration
RATES = {
    "plant_rate_hz": 500,
    "odom_rate_hz": 100,
    "sensor_rate_hz": 100,
    "control_rate_hz": 100,
    "real_time_factor": 0.5,
}
DURATION = 10.0
RESTART_DURATION = 12.0  # time to recover after the restart
REALTIME_A = ROOT / "config" / "realtime" / "a_leader_only.yaml"
ATTEMPTS = 3  # restarts of the killed agent (see the test)
SAFETY = 1.5  # a loaded machine: ages vary within a run


def realtime_a(tmp_path: Path, duration: float = DURATION) -> Path:
    """config/realtime/a_leader_only.yaml (paper run A, the plant at 500 Hz, sensor and
    control at 100 Hz, r = 0.5), ``duration`` s long."""
    doc = yaml.safe_load(REALTIME_A.read_text())
    assert doc["realtime"] == RATES
    doc["time"]["duration"] = duration
    path = tmp_path / "a_realtime.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def without_agent(nodes: dict, agent: int) -> dict:
    """The nodes' statistics with the plant's mean command age over the other agents'
    commands only (while agent ``agent`` was away its held commands aged by seconds)."""
    plant = nodes["plant_sim"]
    kept = [
        v["age_at_use"]
        for topic, v in plant["inputs"].items()
        if not topic.startswith(f"/agent_{agent}/")
    ]
    mean = sum(a["mean_s"] * a["count"] for a in kept) / sum(a["count"] for a in kept)
    return {**nodes, "plant_sim": {**plant, "age_at_use": {"mean_s": mean}}}


def derived_tolerance(scenario_file: Path, nodes: dict) -> tuple[float, float, float]:
    """(tolerance, kappa, h_eff): kappa = the lockstep reference's tail band per second of
    hold at dt = T_c; h_eff from the run's measured mean ages; tolerance = 1.5 kappa h_eff."""
    s = load_scenario(scenario_file)
    t_c = 1.0 / RATES["control_rate_hz"]
    ref = run_reference(replace(s, dt=t_c))
    error = formation_error(ref.z_error)
    kappa = float(error[tail_start(len(error)) :].max()) / t_c
    hold = effective_hold_s(t_c, mean_ages(nodes))
    assert hold is not None and t_c < hold < 0.2, nodes
    return SAFETY * kappa * hold, kappa, hold


def test_realtime_run_a_converges_to_the_band_its_timing_predicts(tmp_path, ros_domain):
    scenario_file = realtime_a(tmp_path)
    out = tmp_path / "run"
    with ShmWatch() as shm:
        result = binform(
            "run",
            str(scenario_file),
            "--out",
            str(out),
            "--mode",
            "realtime",
            "--placement",
            "single+r",  # the loop in one process (at nice -5), the recorder in its own
            "--domain-id",
            str(ros_domain),
            "--quiet",
            timeout=240,
        )
    assert f"realtime: {DURATION:g} s simulated" in result.stderr, result.stderr
    summary = read_summary(out)
    assert summary.mode == "realtime" and summary.failed == [] and summary.realtime is not None
    timed = {f"agent_{i}" for i in range(1, 6)} | {"coarse_sensor", "plant_sim"}
    assert set(summary.realtime) == timed
    for name, stats in summary.realtime.items():
        # each timer ticks on wall time, for at least DURATION / r wall seconds; the plant's
        # falls behind on a loaded machine (sim_lag_s), counts its lost ticks and catches
        # them up: its clock reaches the end, and each of its periods either ticked or was
        # counted lost (a late tick's fraction of a period at most short, per overrun)
        if name == "plant_sim":
            periods = DURATION * stats["rate_hz"]
            assert stats["sim_time_s"] == pytest.approx(DURATION, abs=2 / stats["rate_hz"])
            done = stats["ticks"] + stats["lost_ticks"]
            assert periods - stats["overruns"] - 1 <= done <= periods + 1, stats
        else:
            assert stats["ticks"] > 0.5 * DURATION * stats["rate_hz"], (name, stats)
        assert stats["age_at_use"]["count"] > 0 and stats["age_at_use"]["p99_s"] > 0, name

    # topics at their own rates, recorded as they came
    raw = read_raw(out / "bag")
    assert abs(len(raw["/clock"]) - DURATION * 100) <= 2  # with the odometry, 100 Hz
    # the agents tick on wall time: as long as the plant needed to reach the end
    assert summary.achieved_real_time_factor is not None
    ticks = DURATION * 100 * RATES["real_time_factor"] / summary.achieved_real_time_factor
    assert 0.5 * DURATION * 100 < len(raw["/agent_2/cmd_vel"]) <= ticks + 2
    assert len(raw["/binform/realtime/agent_2"]) >= DURATION

    metrics = json.loads((out / "metrics.json").read_text())
    tolerance, kappa, hold = derived_tolerance(scenario_file, summary.realtime)
    tail = metrics["formation_error"]["tail_max"]
    print(f"tail {tail:.3f}, kappa {kappa:.1f}/s, h_eff {hold * 1e3:.1f} ms, tol {tolerance:.3f}")
    assert tail <= tolerance
    assert tail < metrics["formation_error"]["initial"]  # whatever the load: it converged
    assert metrics["realtime"]["effective_hold_s"] == pytest.approx(hold)
    assert "## Realtime timing" in (out / "report.md").read_text()
    assert processes_of(out) == []
    assert shm.left_behind() == []


def _sim_time(out: Path) -> float:
    """The plant's simulated time from its last progress report (0 before the first), in
    the log of the process that hosts it."""
    done = steps_done(out) if (out / "logs").is_dir() else None
    return done / RATES["plant_rate_hz"] if done else 0.0


def _as_the_loop() -> None:
    """The restarted agent at the loop's priority (binform_sim.run.launcher: nice -5)."""
    with contextlib.suppress(OSError):
        os.nice(REALTIME_NICENESS)


def _pid_of(out: Path, params: str) -> int:
    """The process of the run in ``out`` started with the parameters file ``params``."""
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if str(out / "params" / params).encode() in argv:
            return int(pid)
    raise AssertionError(f"no process with {params} for {out}")


def test_a_restarted_agent_rejoins_and_the_formation_recovers(tmp_path, ros_domain):
    scenario_file = realtime_a(tmp_path, RESTART_DURATION)
    out = tmp_path / "run"
    # agent 3 alone in its process, the rest (recorder too) in one container: 21 CPU-s
    # where 5+r took 38 (2026-12-17; single+agent_3+r failed 2 of 7 tries on 2026-12-16,
    # this placement passed 10 of 10)
    options = ("--mode", "realtime", "--placement", "single+agent_3")
    with ShmWatch() as shm:
        run = background_run(scenario_file, out, ros_domain, *options)
        restarted = None
        try:
            deadline = time.monotonic() + 120
            while _sim_time(out) < 2.0:
                assert run.poll() is None, run.communicate()
                assert time.monotonic() < deadline, "the run did not reach t = 2 s"
                time.sleep(0.1)
            os.kill(_pid_of(out, "agent_3.yaml"), signal.SIGKILL)  # agent_3's own process
            killed_at = _sim_time(out)
            # The user starts it again with its parameters file and the run's environment.
            env = ros_environment(
                ros_domain, RunOptions(out=out), out / "params" / "fastdds_profiles.xml"
            )
            # As a user would: start it, and if it has not acted within 10 s of wall time, stop
            # it and start it again. (Seen once in six restarts: the new process matched its
            # peers but received nothing, as Fast DDS's shared-memory transport can do with a
            # killed peer's port; docs/tutorials/realtime.md.)
            attempts = 0
            while attempts < ATTEMPTS:
                attempts += 1
                log_path = tmp_path / f"agent_3_again_{attempts}.log"
                restarted = subprocess.Popen(
                    [
                        sys.executable,
                        "-m",
                        "binform_agent.node",
                        "--ros-args",
                        "-r",
                        "__node:=agent_3",
                        "--params-file",
                        str(out / "params" / "agent_3.yaml"),
                    ],
                    env=env,
                    stdout=log_path.open("w"),
                    stderr=subprocess.STDOUT,
                    preexec_fn=_as_the_loop,
                )
                acting = time.monotonic() + 10.0
                while time.monotonic() < acting and "acting from" not in log_path.read_text():
                    time.sleep(0.1)
                if "acting from" in log_path.read_text():
                    break
                restarted.send_signal(signal.SIGINT)
                restarted.wait(timeout=30)
            print(f"restart attempts: {attempts}")
            _, stderr = run.communicate(timeout=180)
            assert run.returncode == 0, stderr
            assert restarted.wait(timeout=60) == 0
        finally:
            for proc in (run, restarted):
                if proc is not None and proc.poll() is None:
                    proc.kill()
                    proc.wait()
    summary = read_summary(out)
    assert summary.departed == ["agent_3"] and summary.failed == [] and summary.realtime
    held = summary.realtime["plant_sim"]["inputs"]["/agent_3/cmd_vel"]
    assert held["stale"] > 0  # the plant held agent 3's last command while it was away
    reports = map(parse_report, log_path.read_text().splitlines())
    stats = next(r for r in reports if r and r["kind"] == "realtime")["nodes"]["agent_3"]
    assert stats["ticks"] > 0 and stats["fresh"] > 0  # it rejoined and used fresh signs

    raw = read_raw(out / "bag")
    block = np.asarray(raw["/agent_3/cmd_vel"])
    sec = block[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64)
    nanosec = block[:, 8:12].copy().view("<u4")[:, 0].astype(np.int64)
    stamps = (sec * 1_000_000_000 + nanosec) * 1e-9
    gap = int(np.argmax(np.diff(stamps)))
    # no command while it was away: from the kill until the new process acts (its start-up
    # alone is about 1 s of wall time, 0.5 s simulated at r = 0.5; 0.43 s seen in CI), far
    # longer than the command period (10 ms)
    assert np.diff(stamps)[gap] > 20 / RATES["control_rate_hz"]
    assert killed_at - 1.0 < stamps[gap] and stamps[gap + 1] < RESTART_DURATION - 5.0

    _, traj = read_trajectory(out / "bag")
    error = formation_error(traj.z_error)
    tolerance, kappa, hold = derived_tolerance(scenario_file, without_agent(summary.realtime, 3))
    tail = float(error[tail_start(len(error)) :].max())
    print(
        f"restart: away {stamps[gap]:.2f}-{stamps[gap + 1]:.2f} s, tail {tail:.3f}, "
        f"peak after {float(error[traj.t > stamps[gap]].max()):.3f}, tol {tolerance:.3f}"
    )
    assert tail <= tolerance  # recovered
    assert tail < 0.5 * float(error[traj.t > stamps[gap]].max())
    assert processes_of(out) == []
    assert shm.left_behind() == []


def test_bad_realtime_options_are_refused_before_anything_is_written(tmp_path):
    out = tmp_path / "run"
    lockstep = binform(
        "run", str(REALTIME_A), "--out", str(out), "--real-time-factor", "2", check=False
    )
    assert lockstep.returncode == 2 and "needs --mode realtime" in lockstep.stderr
    too_fast = binform(
        "run",
        str(ROOT / "config" / "paper" / "a_leader_only.yaml"),
        "--out",
        str(out),
        "--mode",
        "realtime",
        "--real-time-factor",
        "10",
        check=False,
    )
    assert too_fast.returncode == 2
    assert "realtime.real_time_factor" in too_fast.stderr and "Fix:" in too_fast.stderr
    assert not out.exists()
