"""What the benchmarks share: `binform run` of a scenario and its run.json, and the
reference run's rate, each measured the way a user runs them."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

from binform_sim.run.summary import RunSummary, read_summary
from binform_sim.testing import cli


def binform_run(scenario: Path, out: Path, *options: str) -> RunSummary:
    """`binform run SCENARIO --out OUT --quiet --overwrite OPTIONS`; its DIR/run.json, or
    RuntimeError with the end of its output."""
    command = cli("run", str(scenario), "--out", str(out), "--quiet", "--overwrite", *options)
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise RuntimeError(f"binform run exited {result.returncode}:\n{result.stderr[-2000:]}")
    return read_summary(out)


def reference_rate(scenario: Path) -> float:
    """Steps/s of the centralized reference run of ``scenario`` (in this process)."""
    from binform_sim.run.reference import run_reference
    from binform_sim.scenario import load_scenario

    s = load_scenario(scenario)
    started = time.perf_counter()
    run_reference(s)
    return s.steps / (time.perf_counter() - started)
