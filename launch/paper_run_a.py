#!/usr/bin/env python3
"""The paper's run A (Sec. 6: leader-only velocity information), launched from Python.

Exactly what ``binform run config/paper/a_leader_only.yaml --out OUT`` does: the launch
description of the scenario (every node with its parameters), launched.

    .venv/bin/python launch/paper_run_a.py --out runs/launch_a
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from binform_sim.launch import LaunchDescription, launch

PAPER_RUN_A = Path(__file__).resolve().parent.parent / "config" / "paper" / "a_leader_only.yaml"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="runs/launch_a", help="the run directory")
    parser.add_argument("--scenario", default=str(PAPER_RUN_A), help="scenario file")
    parser.add_argument(
        "--no-analysis", action="store_true", help="end with the bag (as binform run --no-analysis)"
    )
    args = parser.parse_args()
    run = LaunchDescription.from_scenario(args.scenario, out=args.out, analyze=not args.no_analysis)
    return launch(run)


if __name__ == "__main__":
    sys.exit(main())
