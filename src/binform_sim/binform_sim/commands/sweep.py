"""``binform sweep``: one scenario over a grid of field values, run in parallel, tabulated,
with the band's fitted power laws and plots."""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from binform_common.exit_codes import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_INVALID, EXIT_OK
from binform_sim.commands.scenario_input import load_or_exit
from binform_sim.run.outdir import out_problem
from binform_sim.scenario import ScenarioError, parse_scenario
from binform_sim.scenario.overrides import axis_problems
from binform_sim.sweep.grid import Point, SweepInputError, grid_points, parse_axes
from binform_sim.sweep.jobs import (
    DistributedJob,
    Job,
    ReferenceJob,
    failed,
    one_line,
    refusal,
)
from binform_sim.sweep.plots import band_plot, communication_plot
from binform_sim.sweep.schedule import run_points
from binform_sim.sweep.table import (
    fit_slopes,
    numeric_axes,
    rows_of,
    to_csv,
    to_markdown,
    varied_axes,
)

SWEEP_FILES = ("sweep.csv", "sweep.md", "communication.png", "runs", "scenarios")


def cores() -> int:
    return len(os.sched_getaffinity(0))


def distributed_jobs() -> int:
    """A per-node run of the paper's five agents keeps about 2 cores busy
    (docs/performance.md), but its start-up and analysis leave them idle: on 2 cores two points
    at once took 0.78x the wall time of one at a time (benchmarks/sweep_jobs.py). So 2, or one per
    2 cores beyond 4."""
    return max(2, cores() // 2)


def sweep_out_problem(out: Path, overwrite: bool) -> str | None:
    """Why ``out`` cannot take this sweep (checked before anything is written)."""
    held = sorted(n for n in SWEEP_FILES if (out / n).exists())
    held += sorted(p.name for p in out.glob("band_vs_*.png"))
    return out_problem(out, held, "sweep", overwrite)


def _clear(out: Path) -> None:
    """--overwrite: an earlier sweep's files, nothing else."""
    for name in SWEEP_FILES:
        old = out / name
        if old.is_dir():
            shutil.rmtree(old)
        elif old.exists():
            old.unlink()
    for old in out.glob("band_vs_*.png"):
        old.unlink()


def rerun_command(args: argparse.Namespace) -> str:
    """The command line that makes this sweep again (into the same DIR: --overwrite)."""
    words = ["binform", "sweep", args.scenario]
    for option in args.set:
        words += ["--set", option]
    words += ["--out", args.out, "--engine", args.engine]
    if args.engine == "distributed" and args.placement != "auto":
        words += ["--placement", args.placement]
    if args.tolerance != 0.05:
        words += ["--tolerance", f"{args.tolerance:g}"]
    return shlex.join([*words, "--overwrite"])


def _progress(total: int) -> Any:
    count = 0

    def done(point: Point, row: dict[str, Any]) -> None:
        nonlocal count
        count += 1
        head = f"[{count}/{total}] {point.name}:"
        if row["status"] == "ok":
            print(
                f"{head} ok, band {row['band']:.4g} m, {row['steps']} steps in "
                f"{row['wall_s']:.1f} s",
                flush=True,
            )
        else:
            print(f"{head} {row['status']}: {row.get('error', '')}", flush=True)

    return done


def cmd_sweep(args: argparse.Namespace) -> int:
    base = load_or_exit(args.scenario).document
    out = Path(args.out)
    try:
        axes = parse_axes(args.set or [])
        problems = [str(p) for p in axis_problems(base, axes, args.scenario)]
        if problems:
            raise SweepInputError("\n".join(problems))
        points = grid_points(base, axes)
    except SweepInputError as exc:
        for line in str(exc).splitlines():
            print(f"error: {line}", file=sys.stderr)
        return EXIT_INVALID
    if args.jobs is not None and args.jobs < 1:
        print(f"error: --jobs {args.jobs}: give at least 1", file=sys.stderr)
        return EXIT_INVALID
    problem = sweep_out_problem(out, args.overwrite)
    if problem is not None:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_INVALID
    jobs = args.jobs or (cores() if args.engine == "reference" else distributed_jobs())
    try:
        _clear(out)
        (out / "scenarios").mkdir(parents=True, exist_ok=True)
        (out / "runs").mkdir(exist_ok=True)
        for point in points:
            if point.doc is not None:
                text = yaml.safe_dump(point.doc, sort_keys=False)
                (out / "scenarios" / f"{point.name}.yaml").write_text(text)
    except OSError as exc:
        print(f"error: cannot write {exc.filename or out}: {exc.strerror}", file=sys.stderr)
        return EXIT_FAILED
    options = ["--placement", args.placement, "--tolerance", str(args.tolerance)]

    def start(point: Point) -> Job | dict[str, Any]:
        run_dir = out / "runs" / point.name
        if point.doc is None:
            return failed(point.error or "the values cannot be set together")
        if args.engine == "reference":
            job: Job = ReferenceJob(point, run_dir, args.tolerance)
            return job
        scenario_file = out / "scenarios" / f"{point.name}.yaml"
        try:  # refused values fail here, as in the reference engine, with nothing started
            parse_scenario(point.doc, str(scenario_file))
        except ScenarioError as exc:
            return failed(refusal(exc))
        return DistributedJob(scenario_file, run_dir, options)

    print(
        f"sweep of {args.scenario}: {len(points)} points, engine {args.engine}, "
        f"{jobs} at a time, into {out}",
        file=sys.stderr,
    )
    started = time.monotonic()
    outcome = run_points(points, start, jobs, _progress(len(points)))
    wall = time.monotonic() - started
    for point in points:
        row = outcome.rows.get(point.index)
        if row is not None and (out / "runs" / point.name).is_dir():
            row["run_dir"] = f"runs/{point.name}"
    paths = [a.path for a in axes]
    rows = rows_of(points, outcome.rows)
    fits = fit_slopes(paths, rows)
    numeric = numeric_axes(paths, rows)
    plots = [band_plot(axis, fits, rows, out) for axis in numeric]
    series = [a for a in varied_axes(paths, rows) if a not in numeric]
    trade = communication_plot(series, rows, out)
    plots += [trade] if trade else []
    ok = sum(r["status"] == "ok" for r in rows)
    bad = sum(r["status"] == "failed" for r in rows)
    preamble = [
        f"Scenario `{args.scenario}`, engine `{args.engine}`, {jobs} point(s) at a time; "
        f"{len(rows)} points: {ok} ok, {bad} failed"
        + (", the rest interrupted" if outcome.interrupted else "")
        + f"; {wall:.1f} s in all. Rerun:",
        "",
        "```",
        rerun_command(args),
        "```",
        "",
        "band: the tail band of the formation error, max_k |z~_k| over the last 10 % of the "
        "run (`formation_error.tail_max` of metrics.json); each point's files are in its "
        "run dir (`binform analyze DIR/runs/POINT` for its figures and report).",
    ]
    names = [p.name for p in plots]
    (out / "sweep.csv").write_text(to_csv(paths, rows))
    title = f"Sweep of {Path(args.scenario).name}"
    (out / "sweep.md").write_text(to_markdown(title, preamble, paths, rows, fits, names))
    print(
        f"sweep: {len(rows)} points, {ok} ok, {bad} failed"
        + (", interrupted" if outcome.interrupted else "")
        + f", in {wall:.1f} s",
        file=sys.stderr,
    )
    for f in fits:
        fixed = "".join(f", {a} = {v}" for a, v in f.fixed)
        print(f"  slope of band against {f.axis}{fixed}: {f.fit.text()}", file=sys.stderr)
        if (warning := f.warning()) is not None:
            print(f"  warning: {warning}", file=sys.stderr)
    for r in rows:
        if r["status"] == "failed":
            print(f"  failed: {r['point']}: {one_line(r['error'] or '')}", file=sys.stderr)
    print(f"wrote {out}/sweep.csv, {out}/sweep.md" + "".join(f", {p}" for p in plots))
    if outcome.interrupted:
        return EXIT_INTERRUPTED
    return EXIT_OK if ok else EXIT_FAILED
