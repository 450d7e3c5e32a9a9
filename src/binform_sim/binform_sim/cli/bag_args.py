"""The arguments of binform bag: record, info, recover, play (the ros2 CLI's bag)."""

from __future__ import annotations

import argparse

from binform_sim.cli.common import COMPRESSIONS, DEFAULT_VIEW_PORT, Subparsers, add_command


def add_bag_commands(sub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    bag = add_command(
        sub, "bag", "inspect and replay recorded runs (ros2 bag)", "binform bag info runs/a"
    )
    bsub = bag.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    _bag_record(bsub, par)
    _bag_info(bsub, par)
    _bag_recover(bsub, par)
    _bag_play(bsub, par)


def _bag_record(bsub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform bag record."""
    p = add_command(
        bsub,
        "record",
        "record topics of any live system into an MCAP bag (ros2 bag record)",
        "binform bag record -e '^/agent_1/' -o runs/agent_1_only --duration 10",
        [par["domain"]],
    )
    p.add_argument("topics", nargs="*", metavar="TOPIC", help="the topics to record")
    p.add_argument("-a", "--all", action="store_true", help="every topic (hidden ones not)")
    p.add_argument("-e", "--regex", help="the topics that this regular expression matches")
    p.add_argument("-o", "--output", required=True, help="the bag directory (a new one)")
    p.add_argument(
        "--compression", choices=COMPRESSIONS, default="zstd", help="MCAP chunk compression"
    )
    p.add_argument("--duration", type=float, help="stop after this many seconds (else Ctrl-C)")


def _bag_info(bsub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform bag info."""
    p = add_command(
        bsub, "info", "files, duration, message counts per topic", "binform bag info runs/a"
    )
    p.add_argument("bag", metavar="DIR_OR_BAG", help="a run directory or its bag directory")


def _bag_recover(bsub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform bag recover."""
    p = add_command(
        bsub,
        "recover",
        "rebuild a bag whose recorder died before closing it (ros2 bag reindex)",
        "binform bag recover runs/a",
    )
    p.add_argument("bag", metavar="DIR_OR_BAG", help="a run directory or its bag directory")


def _bag_play(bsub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform bag play."""
    p = add_command(
        bsub,
        "play",
        "republish a bag's messages with their recorded timing",
        "binform bag play runs/a --rate 0.5",
        [par["domain"], par["quiet"]],
    )
    p.add_argument("bag", metavar="DIR_OR_BAG", help="a run directory or its bag directory")
    p.add_argument(
        "--rate",
        "-r",
        type=float,
        default=1.0,
        help="playback speed factor (default 1: real time of the recorded "
        "stamps; 0: as fast as possible)",
    )
    p.add_argument(
        "--topics",
        nargs="+",
        metavar="TOPIC",
        default=None,
        help="replay only these topics (and /clock unless --no-clock)",
    )
    p.add_argument("--loop", "-l", action="store_true", help="replay until Ctrl-C")
    p.add_argument(
        "--clock",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="publish /clock with the replay: the recorded one, or synthesized if "
        "the bag has none (default); --no-clock publishes no /clock at all",
    )
    p.add_argument(
        "--wait-for-subscribers",
        action="store_true",
        help="start only when every replayed topic has a subscriber",
    )
    p.add_argument(
        "--delay",
        type=float,
        default=1.0,
        help="seconds between creating the publishers and the first message, for "
        "discovery (default 1)",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=10.0,
        help="seconds --wait-for-subscribers waits (default 10)",
    )
    p.add_argument(
        "--view",
        nargs="?",
        type=int,
        const=DEFAULT_VIEW_PORT,
        default=None,
        metavar="PORT",
        help="serve the replay live to Foxglove (WebSocket, ws://127.0.0.1:PORT, default "
        f"{DEFAULT_VIEW_PORT}): the topics, a 3D scene of the formation and its error",
    )
