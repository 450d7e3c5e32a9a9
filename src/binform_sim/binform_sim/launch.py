"""The Python API of launch scripts (docs/tutorials/launch-scripts.md; examples in launch/).

A :class:`LaunchDescription` holds a run: the scenario, the options, every node with its
parameters; change it (``override``, ``add_node``, ``external``) and :func:`launch` it.
``binform run`` is exactly ``launch(description_of(command line))``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from binform_sim.commands.launch import launch
from binform_sim.run.description import DescriptionError, LaunchDescription, NodeSpec
from binform_sim.run.plan import RunOptions

__all__ = [
    "DescriptionError",
    "LaunchDescription",
    "NodeSpec",
    "RunOptions",
    "launch",
    "script_description",
    "script_parser",
]


def script_parser(doc: str, out: str, scenario: Path) -> argparse.ArgumentParser:
    """The options a launch script shares with ``binform run``: --out, --scenario (by default
    ``scenario``), --placement and --no-analysis; add a script's own to it."""
    parser = argparse.ArgumentParser(description=doc.strip().splitlines()[0])
    parser.add_argument("--out", default=out, help="the run directory")
    parser.add_argument("--scenario", default=str(scenario), help="scenario file")
    parser.add_argument(
        "--placement", default="auto", help="where the nodes run (as binform run --placement)"
    )
    parser.add_argument(
        "--no-analysis", action="store_true", help="end with the bag (as binform run --no-analysis)"
    )
    return parser


def script_description(args: argparse.Namespace, **options: Any) -> LaunchDescription:
    """The launch description of a script's parsed ``script_parser`` arguments; ``options``:
    further :class:`RunOptions` fields."""
    return LaunchDescription.from_scenario(
        args.scenario,
        out=args.out,
        placement=args.placement,
        analyze=not args.no_analysis,
        **options,
    )
