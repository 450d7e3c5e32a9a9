"""The arguments of the live-graph commands: topic, node and param (the ros2 CLI's)."""

from __future__ import annotations

import argparse

from binform_sim.cli.common import DEFAULT_TIMEOUT_S, Subparsers, add_command, positive


def add_topic_commands(sub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform topic list, echo, info, hz, pub."""
    topic = add_command(
        sub, "topic", "inspect the live topics of a run (ros2 topic)", "binform topic list -t"
    )
    tsub = topic.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    _topic_pub(tsub, par)
    _topic_list(tsub, par)
    _topic_echo(tsub, par)
    _topic_hz(tsub, par)
    _topic_info(tsub, par)


def _topic_pub(tsub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform topic pub."""
    p = add_command(
        tsub,
        "pub",
        "publish a message on a topic (ros2 topic pub): at --rate Hz until Ctrl-C, --once, or "
        "--times N; on a running binform run's topic this ends the run (a foreign publisher)",
        "binform topic pub /poke std_msgs/msg/String '{data: hello}' --once",
        [par["domain"]],
    )
    p.add_argument("topic", help="topic name")
    p.add_argument("type", help="message type, e.g. geometry_msgs/msg/TwistStamped")
    p.add_argument("values", nargs="?", default="", help="the fields as YAML, e.g. '{data: hello}'")
    p.add_argument("--rate", type=float, default=1.0, help="messages per second (default 1)")
    count = p.add_mutually_exclusive_group()
    count.add_argument("--once", action="store_true", help="one message, then exit")
    count.add_argument("--times", type=int, default=None, help="N messages, then exit")
    p.add_argument(
        "-w",
        "--wait-matching-subscriptions",
        type=int,
        default=None,
        metavar="N",
        help="first wait for N matched subscriptions (default 1 with --once/--times, else 0)",
    )
    p.add_argument(
        "--timeout",
        type=positive,
        default=DEFAULT_TIMEOUT_S,
        help=f"seconds to wait for the subscriptions of -w (default {DEFAULT_TIMEOUT_S:g})",
    )


def _topic_list(tsub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform topic list."""
    graph = [par["graph"]]
    p = add_command(
        tsub,
        "list",
        "names (and types) of the discovered topics",
        "ROS_DOMAIN_ID=7 binform topic list -t",
        graph,
    )
    p.add_argument("-t", "--show-types", action="store_true", help="also show each type")
    p.add_argument(
        "--include-hidden-topics",
        action="store_true",
        help="also topics with a token starting with '_'",
    )


def _topic_echo(tsub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform topic echo."""
    graph = [par["graph"]]
    p = add_command(
        tsub,
        "echo",
        "print the messages of a topic (YAML or CSV)",
        "binform topic echo /edge_1/sign --count 3",
        graph,
    )
    p.add_argument("topic", help="topic name, e.g. /agent_1/odom")
    p.add_argument(
        "type",
        nargs="?",
        default=None,
        help="message type, e.g. nav_msgs/msg/Odometry (default: from the graph)",
    )
    p.add_argument("--once", action="store_true", help="print one message and exit")
    p.add_argument("--count", type=int, default=None, help="exit after N messages")
    p.add_argument(
        "--csv",
        action="store_true",
        help="one CSV row per message, after a header of flattened field names",
    )


def _topic_hz(tsub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform topic hz."""
    graph = [par["graph"]]
    p = add_command(
        tsub, "hz", "receive rate of a topic", "binform topic hz /clock --duration 5", graph
    )
    p.add_argument("topic", help="topic name, e.g. /clock")
    p.add_argument("type", nargs="?", default=None, help="message type (default: from the graph)")
    p.add_argument(
        "--window",
        "-w",
        type=int,
        default=10000,
        help="periods the statistics cover (default 10000)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        help="stop after S seconds of measuring and print the final statistics",
    )
    p.add_argument(
        "--period",
        type=positive,
        default=1.0,
        help="seconds between printed statistics (default 1)",
    )


def _topic_info(tsub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform topic info."""
    graph = [par["graph"]]
    p = add_command(
        tsub,
        "info",
        "type, publishers and subscriptions of a topic",
        "binform topic info /agent_2/cmd_vel -v",
        graph,
    )
    p.add_argument("topic", help="topic name")
    p.add_argument(
        "-v", "--verbose", action="store_true", help="every endpoint's node, type, GID and QoS"
    )


def add_node_commands(sub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform node list, info."""
    graph = [par["graph"]]
    node = add_command(
        sub, "node", "inspect the live nodes of a run (ros2 node)", "binform node list"
    )
    nsub = node.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    p = add_command(
        nsub, "list", "fully qualified names of the discovered nodes", "binform node list -a", graph
    )
    p.add_argument("-a", "--all", action="store_true", help="also hidden nodes ('_...')")
    p = add_command(
        nsub,
        "info",
        "what a node publishes, subscribes to and serves",
        "binform node info /agent_2",
        graph,
    )
    p.add_argument("node", help="node name, e.g. /agent_2")
    p.add_argument("--include-hidden", action="store_true", help="also hidden topics and services")


def add_param_commands(sub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform param list, get, dump."""
    graph = [par["graph"]]
    param = add_command(
        sub,
        "param",
        "the parameters of a live node, read-only (ros2 param)",
        "binform param dump /agent_2",
    )
    psub = param.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    for name, what, example in (
        ("list", "names of a node's parameters", "binform param list /agent_2"),
        ("get", "one parameter's value", "binform param get /agent_2 dt"),
        ("dump", "every parameter as a ros__parameters YAML file", "binform param dump /plant_sim"),
    ):
        p = add_command(psub, name, what, example, graph)
        p.add_argument("node", help="node name, e.g. /agent_2")
        if name == "get":
            p.add_argument("name", help="parameter name, e.g. dt")
