"""A recorded run into pandas and Parquet (``binform_sim.open_run``, ``binform export``):
the tables pandas and pyarrow read back hold the bag's arrays, indexed by simulation time."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import binform_sim
from binform_sim.bag.reader import read_trajectory
from support import RecordedRun, binform

pytestmark = [pytest.mark.integration, pytest.mark.xdist_group("paper_run_d")]


def test_a_bag_run_into_pandas_and_parquet(paper_run_d: RecordedRun, tmp_path: Path) -> None:
    import pandas as pd
    import pyarrow.parquet as pq

    _, bag = read_trajectory(paper_run_d.out / "bag")
    run = binform_sim.open_run(paper_run_d.out)
    assert run.source == "bag" and run.run_info is not None  # run.json beside the bag
    frame = run.to_pandas("xi_hat")  # the observer's estimates (run D)
    assert frame.index.name == "t" and np.array_equal(frame.index.to_numpy(), bag.t)
    assert np.array_equal(frame["agent_4.y"].to_numpy(), bag.xi_hat[:, 3, 1], equal_nan=True)

    result = binform("export", str(paper_run_d.out), "--format", "parquet", "--out", str(tmp_path))
    assert "tables of 501 rows (bag run)" in result.stdout, result.stdout
    names = {p.stem for p in tmp_path.glob("*.parquet")}
    assert {"x", "z_error", "signs", "sent", "theta", "xi_hat", "v_star"} <= names
    signs = pq.read_table(tmp_path / "signs.parquet").to_pandas().set_index("t")
    assert list(signs.columns[:2]) == ["edge_1.x", "edge_1.y"]
    assert np.array_equal(signs.to_numpy().reshape(bag.signs.shape), bag.signs)
    binform("export", str(paper_run_d.out), "--signals", "u", "--out", str(tmp_path / "csv"))
    u = pd.read_csv(tmp_path / "csv" / "u.csv", index_col="t")
    assert np.array_equal(u.to_numpy().reshape(bag.u.shape), bag.u)  # every digit
