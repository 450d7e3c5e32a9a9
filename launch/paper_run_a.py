#!/usr/bin/env python3
"""The paper's run A (Sec. 6: leader-only velocity information), launched from Python.

Exactly what ``binform run config/paper/a_leader_only.yaml --out OUT`` does: the launch
description of the scenario (every node with its parameters), launched.

    .venv/bin/python launch/paper_run_a.py --out runs/launch_a
"""

from __future__ import annotations

import sys
from pathlib import Path

from binform_sim.launch import launch, script_description, script_parser

PAPER_RUN_A = Path(__file__).resolve().parent.parent / "config" / "paper" / "a_leader_only.yaml"


def main() -> int:
    args = script_parser(__doc__, out="runs/launch_a", scenario=PAPER_RUN_A).parse_args()
    return launch(script_description(args))


if __name__ == "__main__":
    sys.exit(main())
