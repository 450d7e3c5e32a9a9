"""What the argument modules share: defaults, an argparse type, the options several
commands take (defined once), and how a command's parser is made (its help, description and
example)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import TypeAlias

COMPRESSIONS = ("zstd", "lz4", "none")  # binform_sim.bag.compression.COMPRESSIONS
DEFAULT_TIMEOUT_S = 10.0
DEFAULT_SETTLE_S = 2.0
DEFAULT_EMPTY_AFTER_S = 3.0
DEFAULT_VIEW_PORT = 8765  # binform_sim.view.config.DEFAULT_PORT (checked by a unit test)


def positive(text: str) -> float:
    """argparse type: a number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r}: give a positive number")
    return value


def shared_options() -> dict[str, argparse.ArgumentParser]:
    """Options that several commands share, defined once."""

    def parent() -> argparse.ArgumentParser:
        return argparse.ArgumentParser(add_help=False)

    tolerance, quiet, domain, discovery = parent(), parent(), parent(), parent()
    tolerance.add_argument(
        "--tolerance",
        type=positive,
        default=0.05,
        help="formation error tolerance in m for the settling time and the "
        "formation claim (default 0.05)",
    )
    quiet.add_argument("--quiet", action="store_true", help="no progress output")
    domain.add_argument(
        "--domain-id",
        type=int,
        default=None,
        help="ROS_DOMAIN_ID (default: ROS_DOMAIN_ID from the environment, else 0)",
    )
    discovery.add_argument(
        "--timeout",
        type=positive,
        default=DEFAULT_TIMEOUT_S,
        help=f"seconds to wait for discovery (default {DEFAULT_TIMEOUT_S:g})",
    )
    discovery.add_argument(
        "--settle",
        type=positive,
        default=DEFAULT_SETTLE_S,
        help="discovery is done when the answer stays the same this many "
        f"seconds (default {DEFAULT_SETTLE_S:g})",
    )
    changes = parent()
    changes.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="change a field of the scenario for this run, as binform sweep --set names it "
        "(e.g. time.duration=5, initial.x[2][0]=1.5, 'sensing.default.noise=0.01'); "
        "repeatable; the run records the changed scenario",
    )
    discovery.add_argument(
        "--empty-after",
        type=positive,
        default=DEFAULT_EMPTY_AFTER_S,
        help="give up after this many seconds if no other node is on the domain at all "
        f"(default {DEFAULT_EMPTY_AFTER_S:g}; --timeout is the wait for what is asked)",
    )
    graph = argparse.ArgumentParser(add_help=False, parents=[domain, discovery])
    return {
        "tolerance": tolerance,
        "quiet": quiet,
        "domain": domain,
        "graph": graph,
        "changes": changes,
    }


Subparsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"


def add_command(
    sub: Subparsers,
    name: str,
    help_: str,
    example: str,
    parents: Sequence[argparse.ArgumentParser] = (),
) -> argparse.ArgumentParser:
    parser: argparse.ArgumentParser = sub.add_parser(
        name,
        help=help_,
        description=help_[:1].upper() + help_[1:] + ".",
        epilog=f"example: {example}",
        parents=list(parents),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    return parser
