"""``binform sweep --engine distributed``: each point a real `binform run` (its own processes,
its own ROS domain, a real bag), two at a time; its band equals the reference engine's for
the same point (the lockstep run reproduces the reference run); a refused value is a failed
row; nothing is left running."""

from __future__ import annotations

import pytest

from support import PAPER, binform, processes_of, sweep_rows

pytestmark = pytest.mark.integration

SETS = ["--set", "time.dt=0.01,0.005,0.003", "--set", "time.duration=1"]


def test_distributed_sweep_points_equal_the_reference_engine(tmp_path):
    scenario = str(PAPER / "a_leader_only.yaml")
    dist, ref = tmp_path / "dist", tmp_path / "ref"
    result = binform(
        "sweep", scenario, *SETS, "--engine", "distributed", "--jobs", "2", "--out", str(dist),
        "--placement", "single",  # each point one process: what the test needs of a run
    )  # fmt: skip
    binform("sweep", scenario, *SETS, "--out", str(ref))
    got, want = sweep_rows(dist), sweep_rows(ref)
    assert [r["status"] for r in got] == ["ok", "ok", "failed"]
    assert "time.duration: is not a whole number of steps of dt=0.003" in got[2]["error"]
    for d, r in zip(got[:2], want[:2]):
        assert d["band"] == r["band"] and d["steps"] == r["steps"], (d, r)
        run = dist / d["run_dir"]
        assert (run / "bag").is_dir() and (run / "run.json").is_file()
        # counted in the bag: one sign per edge per step, as the periodic sensor sends
        assert float(d["messages_per_edge_per_s"]) == (int(d["steps"]) + 1) / 1.0
    lines = [x for x in result.stdout.splitlines() if x.startswith("[")]
    assert len(lines) == 3 and sum(": ok, band " in x for x in lines) == 2
    assert processes_of(dist) == []  # no node of any point outlives the sweep
