"""`binform run` refuses what it cannot do before it writes or starts anything: an --out that
holds a run, is a file, or cannot be written; a --domain-id out of range; a --prefix or a
--placement naming no process or node; a --pace that is no pace or too slow for --timeout.
And how a failure reads: signals by name."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from binform_common.exit_codes import exit_text
from binform_sim.run.summary import read_summary
from binform_sim.scenario import load_scenario
from support import PAPER, bag_counts, binform, binform_all, processes_of, shortened

pytestmark = pytest.mark.integration


def run(scenario: Path, out: Path, *options: str):
    return binform(
        "run", str(scenario), "--out", str(out), "--quiet", "--placement", "single", *options,
        check=False, timeout=120,
    )  # fmt: skip


def test_out_rules_and_early_refusals(tmp_path: Path) -> None:
    scenario = shortened("a_leader_only", tmp_path, 0.1)
    earlier = tmp_path / "earlier"
    earlier.mkdir()
    (earlier / "metrics.json").write_text("{}")  # an earlier run's file, no bag
    (earlier / "notes.txt").write_text("mine")
    result = run(scenario, earlier)
    assert result.returncode == 2 and "already holds a run (metrics.json)" in result.stderr
    assert sorted(p.name for p in earlier.iterdir()) == ["metrics.json", "notes.txt"]

    a_file = tmp_path / "file"
    a_file.write_text("x")
    result = run(scenario, a_file)
    assert result.returncode == 2 and "is a file, not a directory" in result.stderr

    # refused before writing (2), or, where the mode bits do not bind (root), on the first
    # write (1): one line either way, no traceback
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    for where in (Path("/proc/binform_test_out"), locked / "out"):
        result = run(scenario, where)
        if result.returncode == 0:
            assert os.geteuid() == 0 and where.parent == locked  # root writes there
            continue
        assert result.returncode in (1, 2) and "cannot write" in result.stderr, result.stderr
        assert "Traceback" not in result.stderr and len(result.stderr.splitlines()) == 1

    fresh = tmp_path / "fresh"
    refusals = (
        (["--domain-id", "999"], "outside 0..232"),
        (["--prefix", "agent_9=true"], "no process 'agent_9'"),
        (["--prefix", "agent_1"], "PROCESS=COMMAND"),
        (["--placement", "0"], "--placement '0': use auto"),
        (["--placement", "single+agent_9"], "no node agent_9 in this run"),
        (["--placement", "99"], "99 containers for 5 agents; give at most 5"),
        (["--static-peers", "not an ip;;;"], "'not an ip' is not an IP address or a host name"),
        (["--prefix", "container_1=/nonexistent/prog"], "is not a program found on PATH"),
        (["--pace", "-1"], "--pace -1: give a positive number"),
        (["--pace", "1e-5"], "would take 100 s of wall time, over half of --timeout 30 s"),
        (["--pace", "1", "--mode", "realtime"], "--pace is for lockstep runs"),
        (["--set", "time.dt=0.001,0.002"], "gives 2 values; a run takes one per field"),
        (["--set", "time.dtt=1"], "time.dtt is not a field the scenario can hold"),
        (["--set", "time.duration=-1"], "time.duration"),
    )
    results = binform_all(  # each its own process, all at once
        *(
            ["run", str(scenario), "--out", str(fresh), "--quiet", "--placement", "single", *option]
            for option, _ in refusals
        )
    )
    for (option, words), result in zip(refusals, results):
        assert result.returncode == 2 and words in result.stderr, (option, result.stderr)
    assert not fresh.exists()  # refused before the first byte was written
    assert processes_of(fresh) == []


def test_overwrite_replaces_the_earlier_run_and_keeps_other_files(tmp_path: Path) -> None:
    """Also a run of a field changed on the command line (--set): it runs and records the
    changed scenario, and run.json names the change."""
    out = tmp_path / "run"
    out.mkdir()
    (out / "report.md").write_text("stale")
    (out / "notes.txt").write_text("mine")
    result = run(PAPER / "a_leader_only.yaml", out, "--overwrite", "--set", "time.duration=0.1")
    assert result.returncode == 0, result.stderr
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "report.md").read_text() != "stale" and (out / "bag").is_dir()
    assert not any(p.name.startswith(".run.json") for p in out.iterdir())  # atomic write
    assert read_summary(out).changes == ["time.duration=0.1"]  # run.json's "set"
    assert bag_counts(out / "bag")["/clock"] == 101  # 0.1 s at dt = 1 ms
    recorded = load_scenario(out / "scenario.yaml")
    assert recorded.duration == 0.1 and recorded.dt == 0.001
    assert (out / "scenario.yaml").read_text().startswith("# ")  # says what was changed


def test_signal_deaths_are_named() -> None:
    assert exit_text(-9) == "killed by SIGKILL" and exit_text(-11) == "killed by SIGSEGV"
    assert exit_text(3) == "exit 3" and exit_text(None) == "exit None"


def test_a_team_too_large_for_this_machine_is_refused_before_anything_is_written(
    tmp_path: Path,
) -> None:
    from binform_sim.run.capacity import PROCESS_MB, available_mb

    free = available_mb()
    assert free is not None
    agents = int(free / PROCESS_MB) + 10  # one process each would not fit here
    scenario = tmp_path / "big.yaml"
    binform(
        "scenario", "generate", "--agents", str(agents), "--duration", "0.1", "--out", str(scenario)
    )
    out = tmp_path / "run"
    result = binform(
        "run", str(scenario), "--out", str(out), "--placement", "per-node", check=False
    )
    assert result.returncode == 2, result.stderr
    assert f"N = {agents} agents in {agents + 3} processes need about" in result.stderr
    assert "--placement single needs about" in result.stderr
    assert not out.exists()
