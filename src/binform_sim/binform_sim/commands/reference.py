"""``binform reference``: the centralized ROS-free reference run, then its analysis."""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from binform_common import files
from binform_common.exit_codes import EXIT_FAILED, EXIT_INVALID, EXIT_OK
from binform_common.files import cannot_write
from binform_sim.analysis.report import analyze_run
from binform_sim.commands.scenario_input import describe, seconds
from binform_sim.run.finite import first_non_finite
from binform_sim.run.progress import Progress
from binform_sim.run.reference import run_info, run_reference
from binform_sim.scenario import ScenarioError
from binform_sim.scenario.overrides import load_changed


def cmd_reference(args: argparse.Namespace) -> int:
    try:
        scenario, text = load_changed(args.scenario, args.set)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    out = Path(args.out)
    print(describe(scenario), file=sys.stderr)
    started = time.perf_counter()
    with Progress(scenario.steps, scenario.dt, quiet=args.quiet) as bar, np.errstate(all="ignore"):
        trajectory = run_reference(scenario, progress=bar.update)  # overflows: checked next
    wall = time.perf_counter() - started
    overflow = first_non_finite(trajectory)
    if overflow is not None:
        print(
            f"error: the reference run failed: {overflow.describe()}; nothing written. Fix: "
            "lower the plant's or the exosystems' gains, the initial state or time.dt",
            file=sys.stderr,
        )
        return EXIT_FAILED
    try:
        out.mkdir(parents=True, exist_ok=True)
        files.write_text(out / "scenario.yaml", text)
        trajectory.save(out / "trajectory.npz")
    except OSError as exc:  # a full disk: each file whole or not written
        print(cannot_write(exc, out, "run the reference again"), file=sys.stderr)
        return EXIT_FAILED
    try:
        metrics = analyze_run(
            out,
            args.tolerance,
            run_info=replace(run_info(scenario, wall), changes=list(args.set or [])),
        )
    except OSError as exc:
        then = f"run `binform analyze {out}` (its trajectory.npz is whole)"
        print(cannot_write(exc, out, then), file=sys.stderr)
        return EXIT_FAILED
    fe = metrics["formation_error"]
    print(
        f"wrote {out}/trajectory.npz, {out}/metrics.json, {out}/report.md: tail max |z~| = "
        f"{fe['tail_max']:.4g}, settles below {args.tolerance:g} at t = "
        f"{seconds(fe['settling_time'])} ({scenario.steps / wall:.0f} steps/s)"
    )
    return EXIT_OK
