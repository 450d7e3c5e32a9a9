"""``binform sweep --seeds K``: every point repeated over K seeds of its random sensing
models, each seed in its point's scenario, a different trajectory per seed, and per point the
mean band with its 95 % interval; the fit takes every seed's point."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from binform_sensor.models import EdgeModel
from binform_sim.cli import main
from binform_sim.sweep.state import differences, spec
from binform_sim.sweep.table import mean_interval
from binform_sim.trajectory import Trajectory
from support import ROOT, sweep_rows

NOISE = ROOT / "config" / "sensing" / "noise.yaml"  # sigma = 0.01 m, seed 1
SEEDS = 5


@pytest.fixture(scope="module")
def seed_sweep(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("seeds") / "mc"
    grid = ["--set", "time.dt=0.004,0.002", "--set", "time.duration=2"]
    grid += ["--set", "sensing.default.dropout=0.2", "--seeds", str(SEEDS), "--jobs", "1"]
    assert main(["sweep", str(NOISE), *grid, "--out", str(out)]) == 0
    return out


def test_each_point_runs_with_k_seeds_recorded_in_its_scenario(seed_sweep):
    table = sweep_rows(seed_sweep)
    assert len(table) == 2 * SEEDS and {r["status"] for r in table} == {"ok"}
    for dt in ("0.004", "0.002"):
        mine = [r for r in table if r["time.dt"] == dt]
        assert [int(r["sensing.seed"]) for r in mine] == [1, 2, 3, 4, 5]  # from the file's 1
        for row in mine:
            doc = yaml.safe_load((seed_sweep / row["run_dir"] / "scenario.yaml").read_text())
            assert doc["sensing"]["seed"] == int(row["sensing.seed"])
            assert doc["sensing"]["default"] == {"noise": 0.01, "dropout": 0.2}
        paths = [Trajectory.load(seed_sweep / r["run_dir"] / "trajectory.npz").x for r in mine]
        for a in range(SEEDS):  # a different run for every seed
            for b in range(a + 1, SEEDS):
                assert not np.array_equal(paths[a], paths[b]), (a, b)


def test_the_mean_band_and_its_interval_are_given_per_point(seed_sweep, capsys):
    table = sweep_rows(seed_sweep)
    md = (seed_sweep / "sweep.md").read_text()
    assert "## Across seeds" in md
    for dt in ("0.004", "0.002"):
        bands = [float(r["band"]) for r in table if r["time.dt"] == dt]
        mean, low, high = mean_interval(bands)
        line = next(x for x in md.splitlines() if x.startswith(f"| time.dt = {dt} | 5 |"))
        assert f"| {mean:.4g} | {low:.4g} .. {high:.4g} |" in line, line
        assert low < mean < high
    fit = next(x for x in md.splitlines() if x.startswith("| time.dt |"))
    assert fit.split("|")[3].strip() == str(2 * SEEDS)  # every seed's point in the one fit
    assert "| sensing.seed |" not in md.split("## Points")[0]  # no slope against the seed


def test_mean_interval_is_the_t_interval_of_the_mean():
    mean, low, high = mean_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    half = 2.7764451051977987 * math.sqrt(2.5) / math.sqrt(5)  # t_{0.975, 4} s / sqrt(n)
    assert mean == 3.0 and low == pytest.approx(3 - half) and high == pytest.approx(3 + half)
    assert math.isnan(mean_interval([2.0])[1])


@pytest.mark.parametrize(
    ("model", "random"),
    [
        (EdgeModel(), False),
        (EdgeModel(noise=0.01), True),
        (EdgeModel(dropout=0.1), True),
        (EdgeModel(band=0.1), True),
        (EdgeModel(band=0.1, band_choice="adversarial"), False),
        (EdgeModel(delay=(2, 2)), False),
        (EdgeModel(delay=(0, 3)), True),
        (EdgeModel(quantizer="hysteresis", delta=0.1, heartbeat=5), False),
    ],
)
def test_a_model_is_random_where_a_seed_changes_what_is_sensed(model, random):
    assert model.random is random


def test_sweeps_differ_in_what_changes_their_points():
    base = {"time": {"dt": 0.01}}
    one = spec("a.yaml", base, [("time.dt", [0.01, 0.02])], "reference", {"tolerance": 0.05})
    assert differences(one, one) == []
    moved = spec("b.yaml", base, [("time.dt", [0.01, 0.02])], "reference", {"tolerance": 0.05})
    assert differences(one, moved) == []  # the same content under another name
    edited = spec("a.yaml", {"time": {"dt": 0.02}}, one["axes"], "reference", one["options"])
    assert differences(one, edited) == [
        "the scenario differs: it ran a.yaml with other content than a.yaml has now"
    ]
    two = spec(
        "a.yaml", base, [("time.dt", [0.01]), ("x", [1])], "distributed", {"tolerance": 0.05}
    )
    assert differences(one, two) == [
        "time.dt: the sweep ran 0.01,0.02; this command gives 0.01",
        "x: the sweep did not sweep it; this command gives 1",
        "--engine: the sweep ran reference; this command gives distributed",
    ]
