"""``binform sweep``: one scenario over a grid of field values, its points run as tasks on a
Dask cluster (a local one by default), tabulated as rows arrive, with the band's fitted power
laws, the spread across seeds, and plots."""

from __future__ import annotations

import argparse
import sys
import time
import uuid
from pathlib import Path
from typing import Any

import yaml

from binform_common import files
from binform_common.exit_codes import EXIT_FAILED, EXIT_INVALID
from binform_common.files import cannot_write
from binform_sim.commands.scenario_input import load_or_exit
from binform_sim.commands.sweep_input import clear_earlier, cluster_of, grid, sweep_out_problem
from binform_sim.commands.sweep_report import report, rerun_command
from binform_sim.sweep import state
from binform_sim.sweep.cluster import Cluster, ClusterError
from binform_sim.sweep.grid import Point, SweepInputError
from binform_sim.sweep.jobs import failed
from binform_sim.sweep.progress import Progress
from binform_sim.sweep.record import SweepRecord
from binform_sim.sweep.schedule import run_points
from binform_sim.sweep.tasks import PointTask


def _where(args: argparse.Namespace, cluster: Cluster) -> str:
    if args.scheduler is None:
        return f"a local Dask cluster of {cluster.threads} workers"
    return f"the Dask cluster at {args.scheduler} ({cluster.threads} worker threads)"


def cmd_sweep(args: argparse.Namespace) -> int:
    base = load_or_exit(args.scenario).document
    out = Path(args.out)
    try:
        axes, points = grid(args, base)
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
        cluster = cluster_of(args)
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
            clear_earlier(out)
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
        return report(
            args, record, summary, outcome.interrupted, time.monotonic() - started, len(kept)
        )
    except OSError as exc:  # a full disk: each table and plot whole or not written
        again = rerun_command(args).removesuffix(" --overwrite") + " --resume"
        then = f"run `{again}` (it runs only the points sweep.json does not hold as ok)"
        print(cannot_write(exc, out, then), file=sys.stderr)
        return EXIT_FAILED
