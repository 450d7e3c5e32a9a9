"""Offline analysis: figures, report, metrics and comparison of shortened paper runs.

Each of the four paper runs is shortened to 2 s and run with ``binform reference`` (in
process), which leaves trajectory.npz, metrics.json, report.md and figures/ behind.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest
import yaml

from binform_sim.analysis.compare import compare_runs
from binform_sim.analysis.metrics import rms_over_time
from binform_sim.analysis.plotting import envelope, upper_envelope
from binform_sim.analysis.report import analyze_run
from binform_sim.cli import main
from binform_sim.trajectory import Trajectory

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "config" / "paper"
DURATION = 2.0

EXPECTED = {
    "a_leader_only": {"trajectories", "switching", "velocities", "formation_error"},
    "b_case1_constant_disturbance": {
        "trajectories",
        "switching",
        "velocities",
        "disturbance",
        "formation_error",
    },
    "c_case2_harmonic_tree": {"trajectories", "switching", "disturbance", "formation_error"},
    "d_sec5_observer": {
        "trajectories",
        "switching",
        "velocities",
        "disturbance",
        "formation_error",
    },
}
PAPER_FIGURE = {
    "a_leader_only": "Fig. 2 [fig:f3]",
    "b_case1_constant_disturbance": "Fig. 5 [fig:f8]",
    "c_case2_harmonic_tree": "Fig. 7 [fig:f11]",
    "d_sec5_observer": "Fig. 9 [fig:f13]",
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """run name -> directory of a 2 s `binform reference` run of that paper scenario."""
    base = tmp_path_factory.mktemp("analysis")
    out: dict[str, Path] = {}
    for name in EXPECTED:
        doc = yaml.safe_load((PAPER / f"{name}.yaml").read_text())
        doc["time"]["duration"] = DURATION
        scenario = base / f"{name}.yaml"
        scenario.write_text(yaml.safe_dump(doc))
        out[name] = base / name
        assert main(["reference", str(scenario), "--out", str(out[name]), "--quiet"]) == 0
    return out


def _png_ok(path: Path) -> None:
    """A real plot: above 20 KB, not blank, many distinct colours."""
    assert path.stat().st_size > 20_000, f"{path} is only {path.stat().st_size} bytes"
    image = mpimg.imread(path)
    assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 500
    rgb = image[..., :3]
    assert float(rgb.var()) > 1e-3, f"{path} is (nearly) blank"
    packed = (rgb.reshape(-1, 3) * 255).astype(np.uint32) @ np.array(
        [1 << 16, 1 << 8, 1], np.uint32
    )
    colours = np.unique(packed)  # one integer per RGB colour
    assert len(colours) > 50, f"{path} has only {len(colours)} colours"


@pytest.mark.parametrize("name", list(EXPECTED))
def test_expected_figures_exist_and_are_real_images(runs: dict[str, Path], name: str) -> None:
    figures = runs[name] / "figures"
    assert {p.stem for p in figures.glob("*.png")} == EXPECTED[name]
    for png in figures.glob("*.png"):
        _png_ok(png)


@pytest.mark.parametrize("name", list(EXPECTED))
def test_report_mentions_every_figure_and_the_paper(runs: dict[str, Path], name: str) -> None:
    report = (runs[name] / "report.md").read_text()
    for figure in EXPECTED[name]:
        assert f"](figures/{figure}.png)" in report
    assert PAPER_FIGURE[name] in report
    for section in ("## What ran", "## Metrics", "## Paper claims", "## Figures"):
        assert section in report
    assert "N, dimension p, edges M | 5, 2," in report
    assert f"{DURATION:g} s" in report


@pytest.mark.parametrize("name", list(EXPECTED))
def test_metrics_json_matches_an_independent_computation(runs: dict[str, Path], name: str) -> None:
    """metrics.json against the definitions, computed here from the trajectory with plain numpy:
    e(t) = max_k |z~_k(t)|, the tail = the last 10 % of the samples, settling = the sample
    after the last one above the tolerance, sign switches = samples where a sign changed."""
    written = json.loads((runs[name] / "metrics.json").read_text())
    traj = Trajectory.load(runs[name] / "trajectory.npz")
    e = np.sqrt((traj.z_error**2).sum(axis=2)).max(axis=1)
    tail = slice(e.size - int(np.ceil(0.1 * e.size)), None)
    fe = written["formation_error"]
    assert fe["initial"] == pytest.approx(e[0], rel=1e-12)
    assert fe["tail_max"] == pytest.approx(e[tail].max(), rel=1e-12)
    assert fe["tail_rms"] == pytest.approx(np.sqrt(np.mean(e[tail] ** 2)), rel=1e-12)
    last_above = np.flatnonzero(e > 0.05)[-1]  # 5 s runs start far from the formation
    settles = traj.t[last_above + 1] if last_above + 1 < e.size else None
    assert fe["settling_time"] == pytest.approx(settles, abs=1e-12)
    assert fe["time_to_tolerance"] == (traj.t[np.argmax(e <= 0.05)] if (e <= 0.05).any() else None)
    xi = np.sqrt((traj.xi**2).sum(axis=2)).max(axis=1)
    assert written["xi"]["peak"] == pytest.approx(xi.max(), rel=1e-12)
    assert written["xi"]["tail_max"] == pytest.approx(xi[tail].max(), rel=1e-12)
    flips = [
        int(np.any(np.diff(traj.signs[:, k], axis=0) != 0, axis=1).sum())
        for k in range(traj.signs.shape[1])
    ]
    assert written["sign_switches"]["per_edge"] == flips
    assert written["run"]["kind"] == "reference" and written["run"]["steps_per_s"] > 0


@pytest.mark.parametrize("name", list(EXPECTED))
def test_claims_follow_the_numbers(runs: dict[str, Path], name: str) -> None:
    metrics = json.loads((runs[name] / "metrics.json").read_text())
    formation = metrics["claims"][0]
    assert formation["met"] == (metrics["formation_error"]["tail_max"] < 0.05)
    verdicts = {c["claim"]: c["verdict"] for c in metrics["claims"]}
    if name == "c_case2_harmonic_tree":
        assert verdicts["theta~ -> 0"] == "not claimed"
    elif name in ("b_case1_constant_disturbance", "d_sec5_observer"):
        assert "disturbance rejected (theta~ -> 0)" in verdicts
    for c in metrics["claims"]:
        if "ratio" in c:
            assert c["met"] == (c["ratio"] <= metrics["thresholds"]["rel_converged"])


def test_reanalysis_with_another_tolerance_rewrites_everything(
    runs: dict[str, Path], tmp_path: Path
) -> None:
    src = runs["a_leader_only"]
    run = tmp_path / "a"
    run.mkdir()
    for name in ("trajectory.npz", "scenario.yaml"):
        (run / name).write_bytes((src / name).read_bytes())
    metrics = analyze_run(run, tolerance=10.0)
    assert metrics["tolerance"] == 10.0 and metrics["claims"][0]["met"] is True
    assert json.loads((run / "metrics.json").read_text())["tolerance"] == 10.0
    assert "tolerance 10 m" in (run / "report.md").read_text()
    assert metrics["run"] is None  # no run.json and no earlier metrics.json here


def test_compare_has_one_row_per_run_and_an_overlay(runs: dict[str, Path], tmp_path: Path) -> None:
    dirs = list(runs.values())
    result = compare_runs(dirs, tmp_path / "cmp")
    assert [r["run"] for r in result.rows] == [d.name for d in dirs]
    for row, d in zip(result.rows, dirs):
        assert row["tail_max_z"] == pytest.approx(
            json.loads((d / "metrics.json").read_text())["formation_error"]["tail_max"]
        )
    lines = result.markdown.strip().splitlines()
    assert len(lines) == 2 + len(dirs) and all(d.name in result.markdown for d in dirs)
    csv_lines = (tmp_path / "cmp" / "compare.csv").read_text().strip().splitlines()
    assert len(csv_lines) == 1 + len(dirs)
    assert (tmp_path / "cmp" / "compare.md").read_text() == result.markdown
    _png_ok(tmp_path / "cmp" / "formation_error_overlay.png")


def test_cli_compare_prints_the_table(
    runs: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    a, b = runs["a_leader_only"], runs["d_sec5_observer"]
    assert main(["compare", str(a), str(b)]) == 0
    out = capsys.readouterr().out
    assert "a_leader_only" in out and "d_sec5_observer" in out and "tail max" in out


def test_cli_analyze_names_what_is_missing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["analyze", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "bag" in err and "trajectory.npz" in err
    (tmp_path / "trajectory.npz").write_bytes(b"")
    assert main(["analyze", str(tmp_path)]) == 2
    assert "scenario.yaml" in capsys.readouterr().err
    assert main(["compare", str(tmp_path / "nowhere")]) == 2


def test_cli_analyze_writes_the_report(
    runs: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = runs["c_case2_harmonic_tree"]
    run = tmp_path / "c"
    run.mkdir()
    for name in ("trajectory.npz", "scenario.yaml"):
        (run / name).write_bytes((src / name).read_bytes())
    assert main(["analyze", str(run), "--tolerance", "0.1"]) == 0
    assert "not claimed" in capsys.readouterr().out
    assert json.loads((run / "metrics.json").read_text())["tolerance"] == 0.1
    assert {p.stem for p in (run / "figures").glob("*.png")} == EXPECTED["c_case2_harmonic_tree"]


def test_validate_does_not_import_matplotlib() -> None:
    code = (
        "import sys; from binform_sim.cli import build_parser; build_parser(); "
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "False"


def test_run_refuses_a_bad_file_before_it_imports_the_pipeline(tmp_path: Path) -> None:
    """``binform run`` reads the scenario before it imports bags, analysis and figures, so a
    bad file is refused as fast as ``binform validate`` refuses it."""
    code = (
        "import sys; from binform_sim.cli import main; "
        f"code = main(['run', 'missing.yaml', '--out', {str(tmp_path / 'out')!r}]); "
        "print(code, sorted(m for m in ('matplotlib', 'binform_sim.commands.launch', "
        "'binform_sim.bag.recovery') if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.stdout.strip() == "2 []", result.stdout + result.stderr
    assert "missing.yaml" in result.stderr and not (tmp_path / "out").exists()


def test_envelope_keeps_the_band_of_a_chattering_signal() -> None:
    t = np.arange(300_001) * 1e-4
    y = np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0) * np.exp(-t / 10)
    te, ye = envelope(t, y, buckets=1000)
    assert te.size <= 2000 and np.all(np.diff(te) >= 0)
    assert ye.max() == y.max() and ye.min() == y.min()
    late = te > 29
    assert ye[late].max() > 0.05 and ye[late].min() < -0.05  # the band is still there
    tu, yu = upper_envelope(t, np.abs(y), buckets=1000)
    assert tu.size <= 1000 and yu.max() == np.abs(y).max()
    short_t, short_y = envelope(t[:100], y[:100])
    assert np.array_equal(short_y, y[:100])


def test_per_edge_rms_has_the_same_digits_in_every_memory_layout() -> None:
    """A bag's z~ (strided, from fancy indexing) and the reference's (C order) hold the same
    values; their per-edge tail rms must agree to the last digit, and equal the plain rms."""
    values = np.random.default_rng(4).normal(size=(3001, 6))
    layouts = [values, np.asfortranarray(values), np.ascontiguousarray(values.T).T]
    results = [rms_over_time(a) for a in layouts]
    assert all(np.array_equal(r, results[0]) for r in results)
    column_by_column = [np.sqrt(np.mean(np.square(values[:, e]))) for e in range(6)]
    assert np.array_equal(results[0], column_by_column)
    assert not all(  # what numpy does without it: the strided sum rounds differently
        np.array_equal(np.mean(a**2, axis=0), np.mean(layouts[0] ** 2, axis=0)) for a in layouts
    )
