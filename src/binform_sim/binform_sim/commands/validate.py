"""``binform validate``: check scenario files without running anything."""

from __future__ import annotations

import argparse

from binform_common.exit_codes import EXIT_OK
from binform_sim.commands.scenario_input import describe, load_or_exit


def cmd_validate(args: argparse.Namespace) -> int:
    for path in args.scenario:
        print(f"ok: {path}: {describe(load_or_exit(path))}")
    return EXIT_OK
