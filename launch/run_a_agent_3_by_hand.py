#!/usr/bin/env python3
"""Run A with agent_3 left for you to start (on a robot, in a debugger, on another host).

The launcher writes agent_3's parameters file and OUT/params/start_agent_3.sh (the exact
command with the run's environment), prints it, starts everything else, and the run waits
(``startup_timeout_s``) until agent_3 joins; then it is the same run as if the launcher had
started agent_3. Same as ``binform run ... --external agent_3``.

    .venv/bin/python launch/run_a_agent_3_by_hand.py --out runs/a_by_hand
    # in another terminal, when it says so:
    sh runs/a_by_hand/params/start_agent_3.sh
"""

from __future__ import annotations

import sys
from pathlib import Path

from binform_sim.launch import launch, script_description, script_parser

PAPER_RUN_A = Path(__file__).resolve().parent.parent / "config" / "paper" / "a_leader_only.yaml"


def main() -> int:
    parser = script_parser(__doc__, out="runs/a_by_hand", scenario=PAPER_RUN_A)
    parser.add_argument("--startup-timeout", type=float, default=300.0, help="seconds to wait")
    args = parser.parse_args()
    run = script_description(args, startup_timeout_s=args.startup_timeout)
    run.external("agent_3")
    return launch(run)


if __name__ == "__main__":
    sys.exit(main())
