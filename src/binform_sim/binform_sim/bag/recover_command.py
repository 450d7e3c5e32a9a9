"""``binform bag recover``: the command, and what it (and a run whose recorder died) says of a
recovered bag; the rebuilding is :mod:`binform_sim.bag.recovery`'s."""

from __future__ import annotations

import argparse
import sys

from binform_common.exit_codes import EXIT_FAILED, EXIT_INVALID, EXIT_OK
from binform_common.files import cannot_write
from binform_sim.bag import recovery
from binform_sim.bag.locate import NotABag, unclosed_bag


def recovered_text(result: recovery.Recovered) -> str:
    counts = result.counts
    return (
        f"recovered {result.messages} messages on {len(counts)} topics, up to "
        f"t = {result.last_ns / 1e9:.3f} s; the damaged original is kept in {result.damaged}"
    )


def cmd_bag_recover(args: argparse.Namespace) -> int:
    try:
        bag = unclosed_bag(args.bag)
        print(recovered_text(recovery.recover(bag)))
    except (NotABag, recovery.NothingToRecover) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except OSError as exc:  # a full disk: the partial copy removed, the bag as it was
        then = f"run `binform bag recover {args.bag}` again (nothing was changed)"
        print(cannot_write(exc, args.bag, then), file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
