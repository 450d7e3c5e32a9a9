"""The arguments of the commands that check and run a scenario: validate, reference, run,
scenario generate, shm clean."""

from __future__ import annotations

import argparse

from binform_sim.cli.common import (
    COMPRESSIONS,
    DEFAULT_VIEW_PORT,
    Subparsers,
    add_command,
    positive,
)


def add_check_commands(sub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform validate and binform reference."""
    p = add_command(
        sub,
        "validate",
        "check scenario files without running anything",
        "binform validate config/paper/*.yaml",
    )
    p.add_argument("scenario", nargs="+", help="scenario YAML file(s)")
    p = add_command(
        sub,
        "reference",
        "centralized ROS-free reference run",
        "binform reference config/paper/a_leader_only.yaml --out runs/a_ref",
        [par["tolerance"], par["quiet"], par["changes"]],
    )
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--out", required=True, help="output directory")


def add_run(sub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform run: the scenario, then its options by what they concern."""
    p = add_command(
        sub,
        "run",
        "distributed run: one process per node, recorded to MCAP",
        "binform run config/paper/a_leader_only.yaml --out runs/a\n"
        "         binform run config/paper/a_leader_only.yaml --set time.duration=5 --out runs/a5",
        [par["tolerance"], par["quiet"], par["changes"]],
    )
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--out", required=True, help="output directory (bag, params, logs, metrics)")
    _network_options(p)
    _process_and_output_options(p)
    _time_and_view_options(p)


def _network_options(p: argparse.ArgumentParser) -> None:
    """Domain, discovery and timeouts."""
    p.add_argument(
        "--domain-id",
        type=int,
        default=None,
        help="ROS_DOMAIN_ID (default: a free one in 1..101, locked for the run)",
    )
    p.add_argument(
        "--namespace",
        default="/",
        metavar="NAME",
        help="ROS namespace of every node and topic of the run, e.g. team_a: "
        "/team_a/agent_1/odom, /team_a/clock (default /); runs in two namespaces may share "
        "a --domain-id",
    )
    p.add_argument(
        "--timeout",
        type=positive,
        default=30.0,
        help="seconds a node may wait for a peer before the run fails (default 30)",
    )
    p.add_argument(
        "--startup-timeout",
        type=positive,
        default=60.0,
        help="seconds the nodes may take to discover each other (default 60)",
    )
    p.add_argument(
        "--transport",
        choices=["udp", "shm"],
        default="udp",
        help="Fast DDS builtin transports: udp (default; with localhost-only "
        "discovery rmw_fastrtps still adds shared memory) or shm",
    )
    p.add_argument(
        "--subnet",
        action="store_true",
        help="discover peers on the subnet (default: localhost only)",
    )


def _process_and_output_options(p: argparse.ArgumentParser) -> None:
    """Processes (placement, prefixes, nodes started by hand) and what the run writes."""
    p.add_argument("--no-record", action="store_true", help="run without the recorder")
    p.add_argument(
        "--no-analysis",
        action="store_true",
        help="end with the bag and run.json: no metrics, report or figures (run "
        "`binform analyze DIR` later)",
    )
    p.add_argument(
        "--prefix",
        action="append",
        metavar="PROCESS=COMMAND",
        help="start a process (a node's name, or container_K) with COMMAND in front, like a "
        "ROS 2 launch prefix: e.g. agent_2='ip netns exec host_2' or "
        "plant_sim='gdb -ex run --args'; repeatable",
    )
    p.add_argument(
        "--static-peers",
        default="",
        metavar="IP;IP...",
        help="ROS_STATIC_PEERS of every node: discover these hosts by unicast (where "
        "multicast is absent; with --subnet)",
    )
    p.add_argument(
        "--placement",
        default="auto",
        help="processes of the run: per-node (every node its own process), single (one "
        "component container), K (K containers, the agents dealt over them), or auto "
        "(default: per-node up to 10 agents, else one container)",
    )
    p.add_argument(
        "--no-in-process",
        action="store_true",
        help="nodes of one container exchange their messages over DDS, as between processes "
        "(default: in-process delivery; for comparison)",
    )
    p.add_argument(
        "--compression",
        choices=COMPRESSIONS,
        default="zstd",
        help="MCAP chunk compression of the bag (default zstd; every MCAP reader reads all three)",
    )
    p.add_argument("--overwrite", action="store_true", help="replace an existing DIR/bag")
    p.add_argument(
        "--external",
        nargs="+",
        metavar="NODE",
        default=[],
        help="nodes you start yourself (on a robot, in a debugger, on another host): their "
        "parameters files and a start script DIR/params/start_NODE.sh are written, the "
        "command is printed, and the run waits --startup-timeout s for them",
    )


def _time_and_view_options(p: argparse.ArgumentParser) -> None:
    """Lockstep or realtime, pacing, and the live view."""
    p.add_argument(
        "--view",
        nargs="?",
        type=int,
        const=DEFAULT_VIEW_PORT,
        default=None,
        metavar="PORT",
        help="serve the run live to Foxglove (WebSocket, ws://127.0.0.1:PORT, default "
        f"{DEFAULT_VIEW_PORT}) once it has started: the topics, a 3D scene of the formation "
        "and its error; outside the lockstep",
    )
    p.add_argument(
        "--mode",
        choices=["lockstep", "realtime"],
        default="lockstep",
        help="lockstep (default: deterministic, equals the reference run) or realtime (every "
        "node on its own timer at the rates of the scenario's realtime: section)",
    )
    p.add_argument(
        "--pace",
        type=float,
        default=0.0,
        metavar="R",
        help="lockstep: at most R simulated seconds per wall second, e.g. 1 to watch a run "
        "live (--view) at the speed of the robots; the run is the same bit for bit "
        "(default: as fast as possible)",
    )
    p.add_argument(
        "--real-time-factor",
        type=positive,
        default=None,
        metavar="R",
        help="realtime mode: simulated seconds per wall second (default: the scenario's "
        "realtime.real_time_factor, else 1)",
    )


def add_scenario_commands(sub: Subparsers) -> None:
    """binform scenario generate."""
    scenario = add_command(
        sub, "scenario", "make scenario files", "binform scenario generate --help"
    )
    gsub = scenario.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    p = add_command(
        gsub,
        "generate",
        "a valid, commented scenario for a team of N agents: a connected "
        "graph, a random formation and z* from it",
        "binform scenario generate --agents 50 --dim 3 --graph random --seed 1 --out big.yaml",
    )
    p.add_argument("--agents", type=int, required=True, help="N")
    p.add_argument("--dim", type=int, default=2, help="p: 1, 2 or 3 (default 2)")
    p.add_argument(
        "--graph",
        choices=["ring", "grid", "random", "complete"],
        default="ring",
        help="the formation graph (default ring)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    who = p.add_mutually_exclusive_group()
    who.add_argument(
        "--leader-only",
        action="store_true",
        default=True,
        help="v* known to agent 1 only (default; Prop. 2)",
    )
    who.add_argument("--all", action="store_true", help="v* known to every agent (Prop. 1)")
    p.add_argument(
        "--disturbance",
        choices=["none", "constant", "harmonic"],
        default="none",
        help="none (default), constant (Prop. 3, Case I) or harmonic (Sec. 5 observer)",
    )
    p.add_argument("--dt", type=positive, default=0.001, help="step in s (default 0.001)")
    p.add_argument("--duration", type=positive, default=10.0, help="T in s (default 10)")
    p.add_argument("--out", default=None, help="file to write (default: standard output)")


def add_shm_commands(sub: Subparsers) -> None:
    """binform shm clean."""
    shm = add_command(
        sub, "shm", "Fast DDS shared-memory files (like fastdds shm)", "binform shm clean --dry-run"
    )
    ssub = shm.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    p = add_command(
        ssub,
        "clean",
        "remove the /dev/shm files of Fast DDS participants that no "
        "longer exist (no live process maps or holds them)",
        "binform shm clean",
    )
    p.add_argument("--dry-run", action="store_true", help="only list what would be removed")
    p.add_argument("-v", "--verbose", action="store_true", help="name every file")
