"""A finished sweep: sweep.csv, sweep.md with the fitted slopes, the spread across seeds and the
plots, its closing lines on stderr, the command that makes it again, and its exit code."""

from __future__ import annotations

import argparse
import shlex
import sys

from binform_common import files
from binform_common.exit_codes import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK
from binform_sim.sweep.jobs import one_line
from binform_sim.sweep.plots import band_plot, communication_plot
from binform_sim.sweep.record import SweepRecord
from binform_sim.sweep.table import (
    design_axes,
    fit_slopes,
    fixed_text,
    numeric_axes,
    seed_groups,
    to_csv,
    to_markdown,
)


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


def report(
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
