"""``binform sweep`` with the reference engine: a dt sweep of paper run A shows the first-order
law of the band (slope 0.8-1.2), a refused value is a failed row, bad input writes nothing.

Run A is shortened to 20 s: over dt = 16, 8, 4, 2 ms the band is then 0.48, 0.26, 0.12,
0.059 m (slope 1.02). Shorter runs have not settled before their last 10 %: at
dt = 8..1 ms the slope is 0.76 with T = 15 s, 0.97 with 20 s (measured).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
import yaml

from binform_sim.analysis.metrics import compute_metrics
from binform_sim.cli import main
from binform_sim.trajectory import Trajectory
from conftest import PAPER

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


def rows(out: Path) -> list[dict[str, str]]:
    with open(out / "sweep.csv") as f:
        return list(csv.DictReader(f))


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
    ok = [r for r in rows(out) if r["status"] == "ok"]
    bands = [float(r["band"]) for r in sorted(ok, key=lambda r: -float(r["time.dt"]))]
    assert bands == sorted(bands, reverse=True)  # a smaller dt, a thinner band
    assert "Warning" not in md  # the law is shown


def test_a_slope_that_shows_no_law_is_flagged(tmp_path, capsys) -> None:
    """Run A at T = 8 s, not settled before its tail (slope 0.10, -0.69 .. 0.88 in the
    issue): the fit says that it shows no law, in sweep.md and on stderr."""
    out = tmp_path / "short"
    args = ["sweep", str(PAPER / "a_leader_only.yaml"), "--set", "time.dt=0.008,0.004,0.002"]
    assert main([*args, "--set", "time.duration=8", "--out", str(out)]) == 0
    said = "the band against time.dt has a slope indistinguishable from 0"
    assert f"warning: {said}" in capsys.readouterr().err
    assert f"**Warning:** {said}" in (out / "sweep.md").read_text()


def test_each_row_is_its_run_directory_measured_again(dt_sweep):
    out, _ = dt_sweep
    for row in rows(out):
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
    table = rows(out)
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
