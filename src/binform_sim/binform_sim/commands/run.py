"""``binform run``: the command line into a launch description, run by the pipeline that
launch scripts use too (binform_sim.commands.launch). The pipeline (bags, analysis) is
imported only once the scenario and options are read, so that a bad one is refused as fast
as ``binform validate`` refuses it."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from binform_common.exit_codes import EXIT_INVALID
from binform_sim.run.description import DescriptionError, LaunchDescription
from binform_sim.run.plan import RunOptions
from binform_sim.scenario.overrides import load_changed


def prefixes_of(args: argparse.Namespace) -> dict[str, list[str]]:
    """--prefix NAME=COMMAND (ValueError for one without a command)."""
    prefixes: dict[str, list[str]] = {}
    for item in args.prefix or []:
        name, sep, command = item.partition("=")
        if not sep or not command.strip():
            raise ValueError(
                f"--prefix {item!r}: give PROCESS=COMMAND, e.g. agent_2='ip netns exec host_2'"
            )
        prefixes[name] = shlex.split(command)
    return prefixes


def run_options(args: argparse.Namespace) -> RunOptions:
    """The options of the run from the command line (ValueError for a bad --prefix)."""
    return RunOptions(
        out=Path(args.out),
        record=not args.no_record,
        timeout_s=args.timeout,
        startup_timeout_s=args.startup_timeout,
        domain_id=args.domain_id,
        localhost_only=not args.subnet,
        transport=args.transport,
        quiet=args.quiet,
        compression=args.compression,
        placement=args.placement,
        prefixes=prefixes_of(args),
        static_peers=args.static_peers,
        view_port=args.view,
        mode=args.mode,
        analyze=not args.no_analysis,
        in_process=not args.no_in_process,
        pace=args.pace,
        namespace=args.namespace,
    )


def description_of(args: argparse.Namespace) -> LaunchDescription:
    """The launch description ``binform run`` makes of its arguments (ValueError if bad)."""
    scenario, text = load_changed(args.scenario, args.set)  # ScenarioError: a ValueError
    if args.real_time_factor is not None and args.mode != "realtime":
        raise ValueError("--real-time-factor needs --mode realtime")
    if args.mode == "realtime":
        from binform_sim.run.preflight import with_factor  # noqa: PLC0415 - after the file

        scenario, problem = with_factor(scenario, args.real_time_factor)
        if problem is not None:
            raise ValueError(problem)
    description = LaunchDescription.of(
        scenario,
        text,
        run_options(args),
        overwrite=args.overwrite,
        tolerance=args.tolerance,
        changes=tuple(args.set),
    )
    description.external(*(args.external or []))
    return description


def cmd_run(args: argparse.Namespace) -> int:
    try:
        description = description_of(args)
    except (ValueError, DescriptionError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    from binform_sim.commands.launch import launch  # noqa: PLC0415 - the heavy part, once valid

    return launch(description)
