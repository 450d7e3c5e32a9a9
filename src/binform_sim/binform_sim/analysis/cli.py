"""``binform analyze`` and ``binform compare``.

Heavy imports (matplotlib, rosbags) happen inside the command functions, so registering
these subcommands keeps ``binform validate`` fast.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

EXIT_OK, EXIT_INVALID = 0, 2


def _seconds(value: float | None) -> str:
    return "never" if value is None else f"{value:.4g} s"


def cmd_analyze(args: argparse.Namespace) -> int:
    from binform_sim.analysis.report import AnalysisError, analyze_run  # noqa: PLC0415

    started = time.perf_counter()
    try:
        metrics = analyze_run(Path(args.dir), args.tolerance)
    except AnalysisError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    out = Path(args.dir)
    fe = metrics["formation_error"]
    print(f"wrote {out}/report.md, {out}/metrics.json and {len(metrics['figures'])} figures in "
          f"{out}/figures ({time.perf_counter() - started:.1f} s): tail max |z~| = "
          f"{fe['tail_max']:.4g}, settles below {args.tolerance:g} at t = "
          f"{_seconds(fe['settling_time'])}")
    for claim in metrics["claims"]:
        print(f"  {claim['verdict']:>28}: {claim['claim']} ({claim['measured']})")
    return EXIT_OK


def cmd_compare(args: argparse.Namespace) -> int:
    from binform_sim.analysis.compare import compare_runs  # noqa: PLC0415
    from binform_sim.analysis.report import AnalysisError  # noqa: PLC0415

    try:
        result = compare_runs([Path(d) for d in args.dirs], Path(args.out) if args.out else None,
                              tolerance=args.tolerance)
    except AnalysisError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    print(result.markdown, end="")
    if result.files:
        print("wrote " + ", ".join(map(str, result.files)), file=sys.stderr)
    return EXIT_OK


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``analyze`` and ``compare`` to the ``binform`` command line."""
    p = subparsers.add_parser("analyze", help="report, metrics and the paper's figures of a "
                              "run directory (bag or reference)")
    p.add_argument("dir", help="run directory: DIR/bag (binform run) or DIR/trajectory.npz "
                   "+ DIR/scenario.yaml (binform reference)")
    p.add_argument("--tolerance", type=float, default=0.05,
                   help="formation error tolerance in m (default 0.05)")
    p.set_defaults(func=cmd_analyze)
    p = subparsers.add_parser("compare", help="key metrics of several runs side by side and "
                              "an overlay of their formation errors")
    p.add_argument("dirs", nargs="+", metavar="DIR", help="run directories")
    p.add_argument("--out", default=None,
                   help="write compare.md, compare.csv and formation_error_overlay.png here")
    p.add_argument("--tolerance", type=float, default=0.05,
                   help="formation error tolerance in m (default 0.05)")
    p.set_defaults(func=cmd_compare)
