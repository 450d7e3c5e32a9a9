"""``binform analyze``, ``binform compare`` and ``binform export``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from binform_common.exit_codes import EXIT_FAILED, EXIT_INVALID, EXIT_OK
from binform_common.files import cannot_write
from binform_sim.analysis.claims import secs
from binform_sim.analysis.compare import compare_runs
from binform_sim.analysis.report import analyze_run
from binform_sim.analysis.runs import AnalysisError


def cmd_analyze(args: argparse.Namespace) -> int:

    started = time.perf_counter()
    try:
        metrics = analyze_run(Path(args.dir), args.tolerance)
    except AnalysisError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except OSError as exc:  # a full disk: each file whole or not written
        print(
            cannot_write(exc, args.dir, f"run `binform analyze {args.dir}` again"), file=sys.stderr
        )
        return EXIT_FAILED
    out = Path(args.dir)
    fe = metrics["formation_error"]
    print(
        f"wrote {out}/report.md, {out}/metrics.json and {len(metrics['figures'])} figures in "
        f"{out}/figures ({time.perf_counter() - started:.1f} s): tail max |z~| = "
        f"{fe['tail_max']:.4g}, settles below {args.tolerance:g} at t = "
        f"{secs(fe['settling_time'])}"
    )
    if "figures_skipped" in metrics:
        print(f"  {metrics['figures_skipped']}")
    for claim in metrics["claims"]:
        print(f"  {claim['verdict']:>28}: {claim['claim']} ({claim['measured']})")
    return EXIT_OK


def cmd_compare(args: argparse.Namespace) -> int:

    try:
        result = compare_runs(
            [Path(d) for d in args.dirs],
            Path(args.out) if args.out else None,
            tolerance=args.tolerance,
        )
    except AnalysisError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except OSError as exc:  # --out on a full disk: each file whole or not written
        print(cannot_write(exc, args.out, "compare again"), file=sys.stderr)
        return EXIT_FAILED
    print(result.markdown, end="")
    if result.files:
        print("wrote " + ", ".join(map(str, result.files)), file=sys.stderr)
    return EXIT_OK


def cmd_export(args: argparse.Namespace) -> int:
    from binform_sim.analysis.export import SIGNALS, open_run  # noqa: PLC0415

    unknown = [s for s in args.signals or [] if s not in SIGNALS]
    if unknown:
        print(
            f"error: --signals: no signal {', '.join(unknown)}; use any of {', '.join(SIGNALS)}",
            file=sys.stderr,
        )
        return EXIT_INVALID
    if args.format == "parquet":
        try:
            import pyarrow  # noqa: F401, PLC0415 - checked before the run is read
        except ImportError:
            print("error: --format parquet needs pyarrow: pip install pyarrow", file=sys.stderr)
            return EXIT_INVALID
    try:
        run = open_run(Path(args.dir))
    except AnalysisError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    out = Path(args.out) if args.out else Path(args.dir) / "export"
    try:
        written = run.export(out, args.format, args.signals)
    except OSError as exc:  # a full disk: the tables written are removed again
        again = f"export again (no table of this export was kept in {out})"
        print(cannot_write(exc, out, again), file=sys.stderr)
        return EXIT_FAILED
    rows = run.trajectory.t.size
    print(
        f"wrote {len(written)} tables of {rows} rows ({run.source} run) to {out}: "
        + ", ".join(p.name for p in written)
    )
    return EXIT_OK
