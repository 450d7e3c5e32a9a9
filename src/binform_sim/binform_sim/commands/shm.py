"""``binform shm clean``: remove the Fast DDS files in /dev/shm that nobody uses."""

from __future__ import annotations

import argparse

from binform_sim.commands.scenario_input import EXIT_OK
from binform_sim.run.shm import remove_stale_segments, stale_segments


def cmd_shm_clean(args: argparse.Namespace) -> int:

    stale = stale_segments() if args.dry_run else remove_stale_segments()
    verb = "would remove" if args.dry_run else "removed"
    if stale:
        print(f"{verb} {len(stale)} stale Fast DDS file(s) from /dev/shm: " + ", ".join(stale))
    else:
        print("no stale Fast DDS files in /dev/shm")
    return EXIT_OK
