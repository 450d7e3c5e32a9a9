#!/usr/bin/env python3
"""Run A plus a node of your own: launch/formation_monitor.py prints the formation error
once a second while the run goes (its output is in OUT/logs/formation_monitor.log).

The monitor is added to the launch description with its command and parameters: the
launcher writes its parameters file, starts it with the run's environment (the run's
ROS_DOMAIN_ID, discovery settings) before the loop, and stops it after.

    .venv/bin/python launch/run_a_with_monitor.py --out runs/a_monitored
"""

from __future__ import annotations

import sys
from pathlib import Path

from binform_sim.launch import launch, script_description, script_parser

HERE = Path(__file__).resolve().parent
PAPER_RUN_A = HERE.parent / "config" / "paper" / "a_leader_only.yaml"


def main() -> int:
    args = script_parser(__doc__, out="runs/a_monitored", scenario=PAPER_RUN_A).parse_args()
    run = script_description(args)
    s = run.scenario
    run.add_node(
        "formation_monitor",
        [sys.executable, str(HERE / "formation_monitor.py")],
        {
            "n": s.n,
            "p": s.p,
            "heads": [h for h, _ in s.edges],
            "tails": [t for _, t in s.edges],
            "z_star": [float(v) for v in s.z_star.ravel()],
        },
    )
    return launch(run)


if __name__ == "__main__":
    sys.exit(main())
