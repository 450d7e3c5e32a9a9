# PYTHON_ARGCOMPLETE_OK
"""The ``binform`` command line: every command's arguments, and one lazy dispatch table.

Each command is a ``cmd_*(args) -> exit code`` function in the room it belongs to; it is
imported only when it runs, so ``binform validate`` never loads rclpy, rosbags or matplotlib.

Exit codes: 0 success, 1 a run failed, 2 invalid input (scenario or arguments), 130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import sys
from collections.abc import Callable, Sequence
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as installed

from binform_common.exit_codes import EXIT_FAILED, EXIT_INTERRUPTED
from binform_common.files import cannot_write, is_disk_error
from binform_sim.cli.analysis_args import add_analysis_commands
from binform_sim.cli.bag_args import add_bag_commands
from binform_sim.cli.common import COMPRESSIONS, DEFAULT_VIEW_PORT, shared_options
from binform_sim.cli.graph_args import add_node_commands, add_param_commands, add_topic_commands
from binform_sim.cli.run_args import (
    add_check_commands,
    add_run,
    add_scenario_commands,
    add_shm_commands,
)
from binform_sim.cli.sweep_args import add_animate, add_sweep

__all__ = ["COMMANDS", "COMPRESSIONS", "DEFAULT_VIEW_PORT", "build_parser", "main"]

COMMANDS = {  # (command, subcommand) -> "module:function"
    ("validate",): "binform_sim.commands.validate:cmd_validate",
    ("reference",): "binform_sim.commands.reference:cmd_reference",
    ("run",): "binform_sim.commands.run:cmd_run",
    ("shm", "clean"): "binform_sim.commands.shm:cmd_shm_clean",
    ("scenario", "generate"): "binform_sim.commands.generate:cmd_generate",
    ("analyze",): "binform_sim.analysis.cli:cmd_analyze",
    ("compare",): "binform_sim.analysis.cli:cmd_compare",
    ("export",): "binform_sim.analysis.cli:cmd_export",
    ("sweep",): "binform_sim.commands.sweep:cmd_sweep",
    ("animate",): "binform_sim.commands.animate:cmd_animate",
    ("topic", "list"): "binform_sim.tools.topic_info:cmd_topic_list",
    ("topic", "echo"): "binform_sim.tools.echo:cmd_topic_echo",
    ("topic", "hz"): "binform_sim.tools.echo:cmd_topic_hz",
    ("topic", "info"): "binform_sim.tools.topic_info:cmd_topic_info",
    ("topic", "pub"): "binform_sim.tools.publish:cmd_topic_pub",
    ("node", "list"): "binform_sim.tools.node_info:cmd_node_list",
    ("node", "info"): "binform_sim.tools.node_info:cmd_node_info",
    ("param", "list"): "binform_sim.tools.params:cmd_param_list",
    ("param", "get"): "binform_sim.tools.params:cmd_param_get",
    ("param", "dump"): "binform_sim.tools.params:cmd_param_dump",
    ("bag", "info"): "binform_sim.bag.info:cmd_bag_info",
    ("bag", "play"): "binform_sim.tools.bag_play:cmd_bag_play",
    ("bag", "recover"): "binform_sim.bag.recover_command:cmd_bag_recover",
    ("bag", "record"): "binform_sim.tools.bag_record:cmd_bag_record",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="binform",
        description="Formation control with "
        "binary information (Jafarian & De Persis): validate, "
        "run, record and analyse.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    par = shared_options()
    add_check_commands(sub, par)
    add_run(sub, par)
    add_scenario_commands(sub)
    add_shm_commands(sub)
    add_analysis_commands(sub, par)
    add_sweep(sub, par)
    add_animate(sub, par)
    add_topic_commands(sub, par)
    add_node_commands(sub, par)
    add_param_commands(sub, par)
    add_bag_commands(sub, par)
    return parser


def version() -> str:
    """The installed binform_sim version."""

    try:
        return installed("binform_sim")
    except PackageNotFoundError:
        return "unknown (not installed)"


def handler(args: argparse.Namespace) -> Callable[[argparse.Namespace], int]:
    """The cmd_* function that runs the parsed command (imported now, not before)."""
    key = tuple(k for k in (args.command, getattr(args, "subcommand", None)) if k)
    module, function = COMMANDS[key].split(":")
    run: Callable[[argparse.Namespace], int] = getattr(importlib.import_module(module), function)
    return run


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    with contextlib.suppress(ImportError):  # shell completion, as the ros2 CLI (docs: install)
        import argcomplete  # noqa: PLC0415

        argcomplete.autocomplete(parser)
    args = parser.parse_args(argv)
    try:
        return int(handler(args)(args))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:  # a disk that takes no more, where a command did not say it
        if not is_disk_error(exc, writes_only=True):
            raise
        print(cannot_write(exc), file=sys.stderr)
        return EXIT_FAILED
