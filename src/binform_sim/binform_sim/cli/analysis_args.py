"""The arguments of the commands that read finished runs: analyze, compare, export."""

from __future__ import annotations

import argparse

from binform_sim.cli.common import Subparsers, add_command


def add_analysis_commands(sub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    p = add_command(
        sub,
        "analyze",
        "report, metrics and the paper's figures of a run directory (bag or reference)",
        "binform analyze runs/a",
        [par["tolerance"]],
    )
    p.add_argument(
        "dir",
        help="run directory: DIR/bag (binform run) or DIR/trajectory.npz "
        "+ DIR/scenario.yaml (binform reference)",
    )
    p = add_command(
        sub,
        "export",
        "a run's signals as tables (CSV or Parquet), one file per signal with the simulation "
        "time t as the first column, for pandas, a notebook or a spreadsheet",
        "binform export runs/a --format parquet --signals x z_error signs",
    )
    p.add_argument("dir", help="run directory (binform run or binform reference)")
    p.add_argument(  # binform_sim.analysis.export.FORMATS (not imported: a light parser)
        "--format", choices=["csv", "parquet"], default="csv", help="default csv"
    )
    p.add_argument(
        "--signals",
        nargs="+",
        metavar="SIGNAL",
        help="only these, out of: x xi u u_hat v_r d d_hat xi_hat eta theta w_d z_error "
        "signs sent v_star w_v (default: every signal the run has)",
    )
    p.add_argument("--out", help="output folder (default DIR/export)")
    p = add_command(
        sub,
        "compare",
        "key metrics of several runs side by side and an overlay of their formation errors",
        "binform compare runs/dt1 runs/dt2 --out runs/cmp",
        [par["tolerance"]],
    )
    p.add_argument("dirs", nargs="+", metavar="DIR", help="run directories")
    p.add_argument(
        "--out",
        default=None,
        help="write compare.md, compare.csv and formation_error_overlay.png here",
    )
