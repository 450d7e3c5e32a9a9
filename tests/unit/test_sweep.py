"""``binform sweep`` with the reference engine: a dt sweep of paper run A shows the first-order
law of the band (slope 0.8-1.2), a refused value is a failed row, bad input writes nothing.

Run A is shortened to 20 s: over dt = 16, 8, 4, 2 ms the band is then 0.48, 0.26, 0.12,
0.059 m (slope 1.02). Shorter runs have not settled before their last 10 %: at
dt = 8..1 ms the slope is 0.76 with T = 15 s, 0.97 with 20 s (measured).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from binform_sim.analysis.metrics import (
    compute_metrics,
    formation_error,
    tail_start,
    time_to_tolerance,
)
from binform_sim.cli import main
from binform_sim.run.reference import run_reference
from binform_sim.scenario import parse_scenario
from binform_sim.sweep.grid import Point
from binform_sim.sweep.jobs import run_reference_point
from binform_sim.sweep.progress import Progress
from binform_sim.trajectory import Trajectory
from support import PAPER, SWEEP_RESULTS, sweep_rows

DTS = [0.016, 0.008, 0.004, 0.002]
REFUSED = 0.003  # 20 s is not a whole number of 3 ms steps


@pytest.fixture(scope="module")
def dt_sweep(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int]:
    out = tmp_path_factory.mktemp("sweep") / "dt"
    values = ",".join(f"{v:g}" for v in [*DTS, REFUSED])
    code = main(
        [
            "sweep",
            str(PAPER / "a_leader_only.yaml"),
            "--set",
            f"time.dt={values}",
            "--set",
            "time.duration=20",
            "--out",
            str(out),
        ]
    )
    return out, code


def test_dt_sweep_shows_the_first_order_law(dt_sweep):
    out, code = dt_sweep
    assert code == 0
    md = (out / "sweep.md").read_text()
    line = next(x for x in md.splitlines() if x.startswith("| time.dt |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2] == "4"  # points in the fit: the refused value is not one of them
    slope = float(cells[3])
    low, high = (float(v) for v in cells[4].split(".."))
    assert 0.8 <= slope <= 1.2, line
    assert low < slope < high and high - low < 0.5, line
    ok = [r for r in sweep_rows(out) if r["status"] == "ok"]
    bands = [float(r["band"]) for r in sorted(ok, key=lambda r: -float(r["time.dt"]))]
    assert bands == sorted(bands, reverse=True)  # a smaller dt, a thinner band
    assert "Warning" not in md  # the law is shown


def test_a_slope_that_shows_no_law_is_flagged(tmp_path, capsys) -> None:
    """Run A at T = 2 s, far from settled (the issue's case was T = 8 s, slope 0.10,
    -0.69 .. 0.88; at 2 s the slope is 0.03, -0.07 .. 0.14): the fit says that it shows no
    law, in sweep.md and on stderr."""
    out = tmp_path / "short"
    args = ["sweep", str(PAPER / "a_leader_only.yaml"), "--set", "time.dt=0.008,0.004,0.002"]
    assert main([*args, "--set", "time.duration=2", "--jobs", "1", "--out", str(out)]) == 0
    said = "the band against time.dt has a slope indistinguishable from 0"
    assert f"warning: {said}" in capsys.readouterr().err
    assert f"**Warning:** {said}" in (out / "sweep.md").read_text()


def test_each_row_is_its_run_directory_measured_again(dt_sweep):
    out, _ = dt_sweep
    for row in sweep_rows(out):
        if row["status"] != "ok":
            continue
        run = out / row["run_dir"]
        metrics = json.loads((run / "metrics.json").read_text())
        assert float(row["band"]) == metrics["formation_error"]["tail_max"]
        again = compute_metrics(Trajectory.load(run / "trajectory.npz"))
        assert float(row["band"]) == again["formation_error"]["tail_max"]
        assert yaml.safe_load((run / "scenario.yaml").read_text())["time"]["dt"] == float(
            row["time.dt"]
        )
        assert int(row["steps"]) == round(20 / float(row["time.dt"]))
        assert float(row["messages_per_edge_per_s"]) == pytest.approx((int(row["steps"]) + 1) / 20)


def test_a_refused_value_is_a_failed_row_and_not_the_end_of_the_sweep(dt_sweep):
    out, _ = dt_sweep
    table = sweep_rows(out)
    assert [r["status"] for r in table] == ["ok"] * 4 + ["failed"]
    bad = table[-1]
    assert float(bad["time.dt"]) == REFUSED
    assert "time.duration: is not a whole number of steps of dt=0.003" in bad["error"]
    assert bad["band"] == ""
    assert "| failed |" in (out / "sweep.md").read_text()


def test_sweep_writes_its_plots_and_the_command_that_reruns_it(dt_sweep):
    out, _ = dt_sweep
    for name in ("band_vs_time.dt.png", "communication.png"):
        assert (out / name).stat().st_size > 10_000, name
    md = (out / "sweep.md").read_text()
    assert f"--set time.dt=0.016,0.008,0.004,0.002,0.003 --set time.duration=20 --out {out}" in md
    assert "![band_vs_time.dt.png](band_vs_time.dt.png)" in md


def test_an_earlier_sweep_is_kept_without_overwrite(dt_sweep, capsys):
    out, _ = dt_sweep
    before = (out / "sweep.csv").read_text()
    code = main(
        ["sweep", str(PAPER / "a_leader_only.yaml"), "--set", "time.dt=0.01"]
        + [
            "--out",
            str(out),
        ]
    )
    assert code == 2
    assert "already holds a sweep" in capsys.readouterr().err
    assert (out / "sweep.csv").read_text() == before


@pytest.mark.parametrize(
    ("option", "says"),
    [
        ("time.dtt=0.001", "--set 'time.dtt=0.001': time.dtt is not a field the scenario can hold"),
        ("initial.x[8][0]=1", "initial.x has 5 entries, so index 8 does not exist"),
        ("time.dt", "give PATH=V1,V2,..."),
    ],
)
def test_a_bad_set_exits_2_naming_it_and_writes_nothing(tmp_path, capsys, option, says):
    out = tmp_path / "never"
    code = main(["sweep", str(PAPER / "a_leader_only.yaml"), "--set", option, "--out", str(out)])
    assert code == 2
    assert says in capsys.readouterr().err
    assert not out.exists()


SWEEP = [sys.executable, "-m", "binform_sim.cli", "sweep", str(PAPER / "a_leader_only.yaml")]
# Two points of the dt sweep: the shortest run (1,250 steps) ends first, and Ctrl-C comes while
# the longest (10,000 steps, a second or more) runs.
CUT = ["--set", "time.dt=0.016,0.002", "--set", "time.duration=20"]


def test_a_row_is_the_reference_run_of_its_point_without_a_cluster(dt_sweep, tmp_path):
    """The row a worker sent back equals the same point run here, in this process, and its
    numbers are that run's by their definitions: the band max e(t) and its rms over the last
    10 % of the samples, the settling time, the steps, one sensor message per edge and step."""
    out, _ = dt_sweep
    first = sweep_rows(out)[0]
    doc = yaml.safe_load((out / "scenarios" / f"{first['point']}.yaml").read_text())
    here = run_reference_point(doc, tmp_path / "here", 0.05)
    assert ["" if here[k] is None else str(here[k]) for k in SWEEP_RESULTS] == [
        first[k] for k in SWEEP_RESULTS
    ]
    s = parse_scenario(doc, "point")
    traj = run_reference(s)
    error = formation_error(traj.z_error)
    tail = error[tail_start(error.size) :]
    settled = time_to_tolerance(traj.t, error, 0.05)[1]
    assert first["status"] == "ok" and int(first["steps"]) == s.steps
    assert float(first["band"]) == float(tail.max())
    assert float(first["band_rms"]) == pytest.approx(float(np.sqrt(np.mean(tail**2))), rel=1e-12)
    assert first["settling_time"] == ("" if settled is None else str(settled))
    assert float(first["messages_per_edge_per_s"]) == pytest.approx((s.steps + 1) / s.duration)


def test_resume_after_ctrl_c_runs_only_the_missing_points(dt_sweep, tmp_path, capsys):
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) after the first point:
    exit 130, the rest interrupted; --resume (here, in this process) runs only those, keeps
    the finished rows as they were, and every row's results equal those of the uninterrupted
    sweep's row of its dt."""
    full, _ = dt_sweep
    out = tmp_path / "cut"
    sweep = subprocess.Popen(
        [*SWEEP, *CUT, "--jobs", "1", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert sweep.stdout is not None
    first = sweep.stdout.readline()
    assert first.startswith("[1/2] 000_time.dt=0.016: ok"), first
    os.killpg(sweep.pid, signal.SIGINT)
    _, err = sweep.communicate(timeout=60)
    assert sweep.returncode == 130, err
    cut = sweep_rows(out)
    assert cut[0]["status"] == "ok" and "interrupted" in {r["status"] for r in cut}, cut
    done_before = [r for r in cut if r["status"] == "ok"]
    assert f"resume with: binform sweep {PAPER / 'a_leader_only.yaml'}" in err
    capsys.readouterr()
    assert main([*SWEEP[3:], *CUT, "--jobs", "1", "--out", str(out), "--resume"]) == 0
    again = capsys.readouterr()
    ran = [x for x in again.out.splitlines() if x.startswith("[")]
    assert len(ran) == 2 - len(done_before)
    assert f"({len(done_before)} done before, {len(ran)} to run)" in again.err
    table = sweep_rows(out)
    uninterrupted = {row["time.dt"]: row for row in sweep_rows(full)}
    assert [row["time.dt"] for row in table] == ["0.016", "0.002"]
    for row in table:
        assert [row[k] for k in SWEEP_RESULTS] == [
            uninterrupted[row["time.dt"]][k] for k in SWEEP_RESULTS
        ]
    for before in done_before:  # kept as they were, wall time and all
        assert next(r for r in table if r["point"] == before["point"]) == before


def test_resume_refuses_another_grid_naming_the_difference(dt_sweep, capsys):
    out, _ = dt_sweep
    before = (out / "sweep.json").read_text()
    grid = ["--set", "time.dt=0.016,0.008", "--set", "time.duration=20", "--tolerance", "0.1"]
    assert (
        main(["sweep", str(PAPER / "a_leader_only.yaml"), *grid, "--out", str(out), "--resume"])
        == 2
    )
    err = capsys.readouterr().err
    assert f"--resume: {out} holds another sweep" in err
    assert (
        "time.dt: the sweep ran 0.016,0.008,0.004,0.002,0.003; this command gives 0.016,0.008"
        in err
    )
    assert "--tolerance: the sweep ran 0.05; this command gives 0.1" in err
    assert (out / "sweep.json").read_text() == before


@pytest.mark.parametrize(
    ("extra", "code", "says"),
    [
        (["--resume"], 2, "holds no sweep to resume (sweep.json is missing); run without --resume"),
        (["--resume", "--overwrite"], 2, "--resume keeps the sweep in --out, --overwrite replaces"),
        (["--seeds", "5"], 2, "--seeds 5: no point of this sweep has a random sensing law"),
        (["--seeds", "1"], 2, "--seeds 1: give from 2 to 1000 seeds"),
        (["--seeds", "3", "--set", "sensing.seed=1,2"], 2, "--seeds and --set sensing.seed=..."),
        (["--scheduler", "tcp://127.0.0.1:9"], 1, "--scheduler tcp://127.0.0.1:9: cannot connect"),
    ],
)
def test_bad_sweep_options_exit_naming_them_and_write_nothing(tmp_path, capsys, extra, code, says):
    out = tmp_path / "never"
    args = ["sweep", str(PAPER / "a_leader_only.yaml"), "--set", "time.dt=0.01", "--out", str(out)]
    assert main([*args, *extra]) == code
    assert says in capsys.readouterr().err
    assert not out.exists()


def test_on_a_terminal_the_progress_is_a_bar_with_the_failed_and_running(capsys):
    point = Point(0, (("time.dt", 0.01),), {}, "000_time.dt=0.01")
    progress = Progress(3, before=1, bar=True)
    progress.running(2)
    progress.done(point, {"status": "failed", "error": "invalid scenario: time.dt"})
    progress.close()
    err = capsys.readouterr().err
    assert "000_time.dt=0.01: failed: invalid scenario: time.dt" in err
    assert "2/3" in err and "1 failed, 2 running" in err
