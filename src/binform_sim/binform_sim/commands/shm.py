"""``binform shm clean``: remove the Fast DDS files in /dev/shm that nobody uses."""

from __future__ import annotations

import argparse

from binform_common.exit_codes import EXIT_OK
from binform_sim.run.shm import remove_stale_segments, stale_segments

SHOWN = 3  # names printed without -v


def cmd_shm_clean(args: argparse.Namespace) -> int:
    stale = stale_segments() if args.dry_run else remove_stale_segments()
    verb = "would remove" if args.dry_run else "removed"
    if not stale:
        print("no stale Fast DDS files in /dev/shm")
        return EXIT_OK
    shown = stale if args.verbose else stale[:SHOWN]
    more = len(stale) - len(shown)
    print(
        f"{verb} {len(stale)} stale Fast DDS file(s) from /dev/shm: {', '.join(shown)}"
        + (f" and {more} more (-v names all)" if more else "")
    )
    return EXIT_OK
