"""A run as tables (binform_sim.analysis.export, ``binform export``): one wide table per
signal with t first, numbers written so that they read back bit for bit."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

import binform_sim
from binform_sim.analysis.export import SIGNALS, table, tables
from binform_sim.cli import main
from support import PAPER


@pytest.fixture(scope="module")
def reference_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Paper run D (observer: every kind of state) for 0.05 s, as binform reference."""
    out = tmp_path_factory.mktemp("export") / "ref"
    code = main(
        ["reference", str(PAPER / "d_sec5_observer.yaml"), "--set", "time.duration=0.05",
         "--quiet", "--out", str(out)]
    )  # fmt: skip
    assert code == 0
    return out


def test_open_run_gives_scenario_arrays_metrics_and_tables(reference_dir: Path) -> None:
    run = binform_sim.open_run(reference_dir)
    assert run.source == "reference" and run.scenario.n == 5 and run.trajectory.t.size == 51
    assert run.metrics["formation_error"]["initial"] > 0
    x = run.table("x")
    assert list(x)[:3] == ["t", "agent_1.x", "agent_1.y"] and len(x) == 1 + 5 * 2
    assert np.array_equal(x["agent_3.y"], run.trajectory.x[:, 2, 1])
    sent = run.table("sent")
    assert list(sent) == ["t"] + [f"edge_{k}" for k in range(1, run.scenario.m + 1)]
    eta = run.table("eta")
    assert "agent_2[0]" in eta and "t" in eta
    assert set(run.signals) <= set(SIGNALS) and "z_error" in run.signals


def test_a_signal_without_columns_has_no_table() -> None:
    from binform_sim.run.reference import run_reference
    from binform_sim.scenario.overrides import load_changed

    no_disturbance = run_reference(
        load_changed(PAPER / "a_leader_only.yaml", ["time.duration=0.01"])[0]
    )
    assert len(table(no_disturbance, "theta")) == 1  # t alone
    assert "theta" not in tables(no_disturbance) and "x" in tables(no_disturbance)
    with pytest.raises(KeyError, match="no signal 'position'"):
        table(no_disturbance, "position")


def test_csv_reads_back_bit_for_bit(reference_dir: Path, tmp_path: Path) -> None:
    code = main(
        ["export", str(reference_dir), "--signals", "z_error", "eta", "--out", str(tmp_path)]
    )
    assert code == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["eta.csv", "z_error.csv"]
    with open(tmp_path / "z_error.csv", newline="") as f:
        header, *rows = list(csv.reader(f))
    expected = binform_sim.open_run(reference_dir).table("z_error")
    assert header == list(expected)
    values = np.array(rows, dtype=float)
    for j, name in enumerate(header):
        assert np.array_equal(values[:, j], expected[name], equal_nan=True), name


def test_export_refuses_what_it_cannot_do(reference_dir: Path, tmp_path: Path, capsys) -> None:
    assert main(["export", str(reference_dir), "--signals", "position"]) == 2
    assert "no signal position; use any of x, xi" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "nothing")]) == 2
    assert "is not a directory" in capsys.readouterr().err
    assert not (reference_dir / "export").exists()  # nothing written by a refusal


def test_the_help_lists_every_signal(capsys) -> None:
    """The parser stays light (it does not import the export module): its list is a copy,
    held to SIGNALS here."""
    with pytest.raises(SystemExit):
        main(["export", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    listed = help_text.split("only these, out of: ")[1].split(" (default")[0].split()
    assert listed == list(SIGNALS)
