"""``binform sweep``: one scenario over a grid of field values, its points run as tasks on a
Dask cluster (a local one by default), tabulated as rows arrive, with the band's fitted power
laws, the spread across seeds, and plots."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
import uuid
from pathlib import Path
from typing import Any

import yaml

from binform_common import files
from binform_common.exit_codes import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_INVALID, EXIT_OK
from binform_common.files import cannot_write
from binform_sim.commands.scenario_input import load_or_exit
from binform_sim.run.outdir import clear, out_problem
from binform_sim.scenario import ScenarioError, parse_scenario
from binform_sim.scenario.fields import parse_axis, path_text
from binform_sim.scenario.overrides import axis_problems
from binform_sim.sweep import state
from binform_sim.sweep.cluster import Cluster, ClusterError, connect
from binform_sim.sweep.grid import Point, SweepInputError, grid_points, parse_axes
from binform_sim.sweep.jobs import failed, one_line
from binform_sim.sweep.plots import band_plot, communication_plot
from binform_sim.sweep.progress import Progress
from binform_sim.sweep.record import SweepRecord
from binform_sim.sweep.schedule import run_points
from binform_sim.sweep.table import (
    SEED_PATH,
    design_axes,
    fit_slopes,
    fixed_text,
    numeric_axes,
    seed_groups,
    to_csv,
    to_markdown,
)
from binform_sim.sweep.tasks import PointTask

SWEEP_FILES = ("sweep.csv", "sweep.md", state.STATE_FILE, "communication.png", "runs", "scenarios")
MAX_SEEDS = 1000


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
    clear(out, [*(out / name for name in SWEEP_FILES), *out.glob("band_vs_*.png")])


def rerun_command(args: argparse.Namespace) -> str:
    """The command line that makes this sweep again (into the same DIR: --overwrite)."""
    words = ["binform", "sweep", args.scenario]
    for option in args.set:
        words += ["--set", option]
    if args.seeds is not None:
        words += ["--seeds", str(args.seeds)]
    words += ["--out", args.out, "--engine", args.engine]
    if args.engine == "distributed" and args.placement != "auto":
        words += ["--placement", args.placement]
    if args.tolerance != 0.05:
        words += ["--tolerance", f"{args.tolerance:g}"]
    return shlex.join([*words, "--overwrite"])


def _has_random_sensing(doc: Any) -> bool:
    try:
        sensing = parse_scenario(doc, "").sensing
    except ScenarioError:
        return False
    return sensing is not None and any(model.random for model in sensing.edges)


def seed_option(base: Any, seeds: int, points: list[Point]) -> str:
    """``sensing.seed=S,S+1,...``: K seeds from the scenario's own (``sensing.seed``, 0 if
    it gives none); SweepInputError if K is out of range or no point has a random sensing
    law (every seed would give the same run)."""
    if not 2 <= seeds <= MAX_SEEDS:
        raise SweepInputError(
            f"--seeds {seeds}: give from 2 to {MAX_SEEDS} seeds (2 at least for an interval)"
        )
    if not any(p.doc is not None and _has_random_sensing(p.doc) for p in points):
        raise SweepInputError(
            f"--seeds {seeds}: no point of this sweep has a random sensing law (noise, "
            "dropout, a random band or a random delay), so every seed gives the same run; "
            "add one to the scenario's sensing: section or sweep one with --set"
        )
    sensing = base.get("sensing") if isinstance(base, dict) else None
    first = sensing.get("seed", 0) if isinstance(sensing, dict) else 0
    first = first if type(first) is int and first >= 0 else 0
    return f"{SEED_PATH}=" + ",".join(str(first + n) for n in range(seeds))


def _grid(args: argparse.Namespace, base: Any) -> tuple[list[Any], list[Point]]:
    """The axes and the points of the grid (SweepInputError naming every fault)."""
    options = list(args.set or [])
    axes = parse_axes(options)
    if args.seeds is not None:
        if any(path_text(a.tokens) == SEED_PATH for a in axes):
            raise SweepInputError(
                f"--seeds and --set {SEED_PATH}=... both give the seeds; give one of them"
            )
        axes.append(parse_axis(seed_option(base, args.seeds, grid_points(base, axes))))
    problems = [str(p) for p in axis_problems(base, axes, args.scenario)]
    if problems:
        raise SweepInputError("\n".join(problems))
    return axes, grid_points(base, axes)


def _cluster(args: argparse.Namespace) -> Cluster:
    """The cluster the points run on; ClusterError naming the fault."""
    default = cores() if args.engine == "reference" else distributed_jobs()
    cluster = connect(args.scheduler, args.jobs or default)
    if cluster.threads == 0:
        cluster.close()
        raise ClusterError(
            f"--scheduler {args.scheduler}: the scheduler has no workers; start some with "
            f"`dask worker {args.scheduler}`"
        )
    return cluster


def _where(args: argparse.Namespace, cluster: Cluster) -> str:
    if args.scheduler is None:
        return f"a local Dask cluster of {cluster.threads} workers"
    return f"the Dask cluster at {args.scheduler} ({cluster.threads} worker threads)"


def cmd_sweep(args: argparse.Namespace) -> int:
    base = load_or_exit(args.scenario).document
    out = Path(args.out)
    try:
        axes, points = _grid(args, base)
    except SweepInputError as exc:
        for line in str(exc).splitlines():
            print(f"error: {line}", file=sys.stderr)
        return EXIT_INVALID
    if args.jobs is not None and args.jobs < 1:
        print(f"error: --jobs {args.jobs}: give at least 1", file=sys.stderr)
        return EXIT_INVALID
    if args.resume and args.overwrite:
        print(
            "error: --resume keeps the sweep in --out, --overwrite replaces it: give one",
            file=sys.stderr,
        )
        return EXIT_INVALID
    options = {"placement": args.placement, "tolerance": args.tolerance}
    if args.engine == "reference":
        options.pop("placement")
    sweep = state.spec(
        args.scenario, base, [(a.path, list(a.values)) for a in axes], args.engine, options
    )
    kept: dict[int, dict[str, Any]] = {}
    if args.resume:
        try:
            old, old_rows = state.read(out)
        except state.StateError as exc:
            print(f"error: --resume: {exc}", file=sys.stderr)
            return EXIT_INVALID
        if differences := state.differences(old, sweep):
            print(f"error: --resume: {out} holds another sweep:", file=sys.stderr)
            for line in differences:
                print(f"error:   {line}", file=sys.stderr)
            print(
                "error: give the same scenario and options, or sweep into a new --out",
                file=sys.stderr,
            )
            return EXIT_INVALID
        kept = {
            p.index: old_rows[p.name]
            for p in points
            if old_rows.get(p.name, {}).get("status") == "ok"
        }
    elif (problem := sweep_out_problem(out, args.overwrite)) is not None:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_INVALID
    try:
        cluster = _cluster(args)
    except ClusterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    try:
        return _sweep(args, cluster, out, axes, points, sweep, kept)
    finally:
        cluster.close()


def _write_inputs(out: Path, points: list[Point], resume: bool) -> str | None:
    """The sweep's folders and each point's scenario file (an earlier sweep's files go
    first unless resuming); why they cannot be written, or None."""
    try:
        if not resume:
            _clear(out)
        (out / "scenarios").mkdir(parents=True, exist_ok=True)
        (out / "runs").mkdir(exist_ok=True)
        for point in points:
            if point.doc is not None:
                text = yaml.safe_dump(point.doc, sort_keys=False)
                files.write_text(out / "scenarios" / f"{point.name}.yaml", text)
    except OSError as exc:
        return cannot_write(exc, out, "sweep again").removeprefix("error: ")
    return None


def _sweep(
    args: argparse.Namespace,
    cluster: Cluster,
    out: Path,
    axes: list[Any],
    points: list[Point],
    sweep: dict[str, Any],
    kept: dict[int, dict[str, Any]],
) -> int:
    if (problem := _write_inputs(out, points, args.resume)) is not None:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_FAILED
    jobs = args.jobs or cluster.threads
    stop_event = f"binform-sweep-{uuid.uuid4().hex[:12]}"
    run_options = ("--placement", args.placement, "--tolerance", str(args.tolerance))

    def task_of(point: Point) -> PointTask | dict[str, Any]:
        if point.doc is None:
            return failed(point.error or "the values cannot be set together")
        return PointTask(
            args.engine, point.doc, str(out.resolve()), point.name, args.tolerance, run_options,
            stop_event,
        )  # fmt: skip

    title = f"Sweep of {Path(args.scenario).name}"
    record = SweepRecord(out, title, sweep, points, [a.path for a in axes], kept)
    progress = Progress(len(points), before=len(kept))

    def done(point: Point, row: dict[str, Any]) -> None:
        record.add(point, row)
        progress.done(point, row)

    todo = [p for p in points if p.index not in kept]
    print(
        f"sweep of {args.scenario}: {len(points)} points"
        + (f" ({len(kept)} done before, {len(todo)} to run)" if args.resume else "")
        + f", engine {args.engine}, {jobs} at a time on {_where(args, cluster)}, into {out}",
        file=sys.stderr,
    )
    print(
        f"dashboard: {cluster.dashboard}"
        if cluster.dashboard is not None
        else "dashboard: none (Dask serves it with bokeh installed)",
        file=sys.stderr,
    )
    started = time.monotonic()
    try:
        outcome = run_points(
            cluster.client, todo, task_of, jobs, done, stop_event, progress.running
        )
    finally:
        progress.close()
    record.update(outcome.rows)
    record.save(final=True)
    summary = f"{jobs} point(s) at a time on {_where(args, cluster)}"
    try:
        return _report(
            args, record, summary, outcome.interrupted, time.monotonic() - started, len(kept)
        )
    except OSError as exc:  # a full disk: each table and plot whole or not written
        again = rerun_command(args).removesuffix(" --overwrite") + " --resume"
        then = f"run `{again}` (it runs only the points sweep.json does not hold as ok)"
        print(cannot_write(exc, out, then), file=sys.stderr)
        return EXIT_FAILED


def _report(
    args: argparse.Namespace,
    record: SweepRecord,
    summary: str,
    interrupted: bool,
    wall: float,
    kept: int,
) -> int:
    """The finished sweep: sweep.csv, sweep.md with the slopes, seeds and plots, the lines on
    stderr; the exit code."""
    out, paths, rows = record.out, record.paths, record.rows()
    fits = fit_slopes(paths, rows)
    numeric = numeric_axes(paths, rows)
    plots = [band_plot(axis, fits, rows, out) for axis in numeric]
    series = [a for a in design_axes(paths, rows) if a not in numeric]
    trade = communication_plot(series, rows, out)
    plots += [trade] if trade else []
    ok = sum(r["status"] == "ok" for r in rows)
    bad = sum(r["status"] == "failed" for r in rows)
    preamble = [
        f"Scenario `{args.scenario}`, engine `{args.engine}`, {summary}; {len(rows)} points: "
        f"{ok} ok, {bad} failed"
        + (", the rest interrupted" if interrupted else "")
        + (f"; {kept} kept from before (--resume)" if kept else "")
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
    files.write_text(out / "sweep.csv", to_csv(paths, rows))
    files.write_text(
        out / "sweep.md", to_markdown(record.title, preamble, paths, rows, fits, names)
    )
    print(
        f"sweep: {len(rows)} points, {ok} ok, {bad} failed"
        + (", interrupted" if interrupted else "")
        + f", in {wall:.1f} s",
        file=sys.stderr,
    )
    for group in seed_groups(paths, rows):
        print(f"  {group.text()}", file=sys.stderr)
    for f in fits:
        fixed = f", {fixed_text(f.fixed)}" if f.fixed else ""
        print(f"  slope of band against {f.axis}{fixed}: {f.fit.text()}", file=sys.stderr)
        if (warning := f.warning()) is not None:
            print(f"  warning: {warning}", file=sys.stderr)
    for r in rows:
        if r["status"] == "failed":
            print(f"  failed: {r['point']}: {one_line(r['error'] or '')}", file=sys.stderr)
    if interrupted:
        again = rerun_command(args).removesuffix(" --overwrite")
        print(f"  resume with: {again} --resume", file=sys.stderr)
    print(f"wrote {out}/sweep.csv, {out}/sweep.md" + "".join(f", {p}" for p in plots))
    if interrupted:
        return EXIT_INTERRUPTED
    return EXIT_OK if ok else EXIT_FAILED
