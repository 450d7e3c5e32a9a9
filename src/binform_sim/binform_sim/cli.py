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

from binform_common.exit_codes import EXIT_INTERRUPTED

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
    ("bag", "recover"): "binform_sim.bag.info:cmd_bag_recover",
    ("bag", "record"): "binform_sim.tools.bag_record:cmd_bag_record",
}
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


def _parents() -> dict[str, argparse.ArgumentParser]:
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


def _add(
    sub: argparse._SubParsersAction,
    name: str,
    help_: str,
    example: str,
    parents: Sequence[argparse.ArgumentParser] = (),
) -> argparse.ArgumentParser:
    return sub.add_parser(
        name,
        help=help_,
        description=help_[:1].upper() + help_[1:] + ".",
        epilog=f"example: {example}",
        parents=list(parents),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def _run_commands(sub: argparse._SubParsersAction, par: dict[str, argparse.ArgumentParser]) -> None:
    p = _add(
        sub,
        "validate",
        "check scenario files without running anything",
        "binform validate config/paper/*.yaml",
    )
    p.add_argument("scenario", nargs="+", help="scenario YAML file(s)")
    p = _add(
        sub,
        "reference",
        "centralized ROS-free reference run",
        "binform reference config/paper/a_leader_only.yaml --out runs/a_ref",
        [par["tolerance"], par["quiet"], par["changes"]],
    )
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--out", required=True, help="output directory")
    p = _add(
        sub,
        "run",
        "distributed run: one process per node, recorded to MCAP",
        "binform run config/paper/a_leader_only.yaml --out runs/a\n"
        "         binform run config/paper/a_leader_only.yaml --set time.duration=5 --out runs/a5",
        [par["tolerance"], par["quiet"], par["changes"]],
    )
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--out", required=True, help="output directory (bag, params, logs, metrics)")
    p.add_argument(
        "--domain-id",
        type=int,
        default=None,
        help="ROS_DOMAIN_ID (default: a free one in 1..101, locked for the run)",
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
    scenario = _add(sub, "scenario", "make scenario files", "binform scenario generate --help")
    gsub = scenario.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    p = _add(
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
    shm = _add(
        sub, "shm", "Fast DDS shared-memory files (like fastdds shm)", "binform shm clean --dry-run"
    )
    ssub = shm.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    p = _add(
        ssub,
        "clean",
        "remove the /dev/shm files of Fast DDS participants that no "
        "longer exist (no live process maps or holds them)",
        "binform shm clean",
    )
    p.add_argument("--dry-run", action="store_true", help="only list what would be removed")
    p.add_argument("-v", "--verbose", action="store_true", help="name every file")


def _analysis_commands(
    sub: argparse._SubParsersAction, par: dict[str, argparse.ArgumentParser]
) -> None:
    p = _add(
        sub,
        "analyze",
        "report, metrics and the paper's figures of a run directory (bag or reference)",
        "binform analyze runs/a",
        [par["tolerance"]],
    )
    p.add_argument(
        "dir",
        help="run directory: DIR/bag (binform run) or DIR/trajectory.npz "
        "+ DIR/scenario.yaml (binform reference)",
    )
    p = _add(
        sub,
        "export",
        "a run's signals as tables (CSV or Parquet), one file per signal with the simulation "
        "time t as the first column, for pandas, a notebook or a spreadsheet",
        "binform export runs/a --format parquet --signals x z_error signs",
    )
    p.add_argument("dir", help="run directory (binform run or binform reference)")
    p.add_argument(  # binform_sim.analysis.export.FORMATS (not imported: a light parser)
        "--format", choices=["csv", "parquet"], default="csv", help="default csv"
    )
    p.add_argument(
        "--signals",
        nargs="+",
        metavar="SIGNAL",
        help="only these, out of: x xi u u_hat v_r d d_hat xi_hat eta theta w_d z_error "
        "signs sent v_star w_v (default: every signal the run has)",
    )
    p.add_argument("--out", help="output folder (default DIR/export)")
    p = _add(
        sub,
        "compare",
        "key metrics of several runs side by side and an overlay of their formation errors",
        "binform compare runs/dt1 runs/dt2 --out runs/cmp",
        [par["tolerance"]],
    )
    p.add_argument("dirs", nargs="+", metavar="DIR", help="run directories")
    p.add_argument(
        "--out",
        default=None,
        help="write compare.md, compare.csv and formation_error_overlay.png here",
    )


def _sweep_commands(
    sub: argparse._SubParsersAction, par: dict[str, argparse.ArgumentParser]
) -> None:
    p = _add(
        sub,
        "sweep",
        "one scenario over a grid of field values, run in parallel: sweep.csv, sweep.md "
        "(table and fitted log-log slopes of the tail band) and plots",
        "binform sweep config/paper/a_leader_only.yaml --set time.dt=0.004,0.002,0.001 "
        "--out runs/dt\n"
        "         binform sweep S.yaml --set time.dt=0.002,0.001 --set time.duration=10,20 "
        "--out runs/grid\n"
        "         binform sweep S.yaml --set time.dt=0.002,0.001 --engine distributed "
        "--out runs/dt_dist\n"
        "         binform sweep config/sensing/noise.yaml --set time.dt=0.004,0.002 --seeds 5 "
        "--out runs/mc --scheduler tcp://HOST:8786",
        [par["tolerance"]],
    )
    p.add_argument("scenario", help="scenario YAML file (the base of every point)")
    p.add_argument(
        "--set",
        action="append",
        required=True,
        metavar="PATH=V1,V2,...",
        help="a field of the scenario and its values: a dotted path (list indices as [i] "
        "or .i, e.g. initial.x[2][0]), values as YAML (0.002, '[1, 1]'); repeat for a grid "
        "over several fields",
    )
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument(
        "--engine",
        choices=["reference", "distributed"],
        default="reference",
        help="reference (default: the centralized ROS-free run, one process per point) or "
        "distributed (binform run per point, each on a free ROS domain)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="points run at once (default: the core count for reference; for distributed "
        "2, or one per 2 cores beyond 4; with --scheduler, the cluster's worker threads); "
        "a local cluster gets this many workers",
    )
    p.add_argument(
        "--placement",
        default="auto",
        help="distributed engine: binform run --placement of every point (default auto)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the points on the Dask cluster of this scheduler (tcp://HOST:PORT; workers "
        "started with `dask worker ADDRESS`) instead of a local cluster sized to this machine",
    )
    p.add_argument(
        "--seeds",
        type=int,
        default=None,
        metavar="K",
        help="repeat every point with K seeds of its random sensing models (sensing.seed = "
        "the scenario's seed and the K - 1 after it): sweep.md gives the mean band and its "
        "95 %% interval per point, the slopes fit every seed",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="run only the points of the sweep in --out that have no ok row (the same "
        "scenario, --set, --seeds and options; a different grid is refused)",
    )
    p.add_argument("--overwrite", action="store_true", help="replace an earlier sweep in --out")
    p = _add(
        sub,
        "animate",
        "an animation of a run: the agents, their edges coloured by the current sign, "
        "the desired shape as a ghost (MP4 with ffmpeg, else GIF)",
        "binform animate runs/a --frames 300 --fps 25",
    )
    p.add_argument(
        "dir",
        help="run directory: DIR/bag (binform run) or DIR/trajectory.npz + "
        "DIR/scenario.yaml (binform reference, a sweep point)",
    )
    p.add_argument(
        "--out",
        default=None,
        help="file to write, .mp4 or .gif (default DIR/animation.mp4 if ffmpeg is "
        "present, else DIR/animation.gif)",
    )
    p.add_argument(
        "--frames", type=int, default=200, help="frames, evenly spaced in time (default 200)"
    )
    p.add_argument("--fps", type=int, default=20, help="frames per second (default 20)")


def _graph_commands(
    sub: argparse._SubParsersAction, par: dict[str, argparse.ArgumentParser]
) -> None:
    graph = [par["graph"]]
    topic = _add(
        sub, "topic", "inspect the live topics of a run (ros2 topic)", "binform topic list -t"
    )
    tsub = topic.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    p = _add(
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
    p = _add(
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
    p = _add(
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
    p = _add(tsub, "hz", "receive rate of a topic", "binform topic hz /clock --duration 5", graph)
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
    p = _add(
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
    node = _add(sub, "node", "inspect the live nodes of a run (ros2 node)", "binform node list")
    nsub = node.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    p = _add(
        nsub, "list", "fully qualified names of the discovered nodes", "binform node list -a", graph
    )
    p.add_argument("-a", "--all", action="store_true", help="also hidden nodes ('_...')")
    p = _add(
        nsub,
        "info",
        "what a node publishes, subscribes to and serves",
        "binform node info /agent_2",
        graph,
    )
    p.add_argument("node", help="node name, e.g. /agent_2")
    p.add_argument("--include-hidden", action="store_true", help="also hidden topics and services")
    param = _add(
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
        p = _add(psub, name, what, example, graph)
        p.add_argument("node", help="node name, e.g. /agent_2")
        if name == "get":
            p.add_argument("name", help="parameter name, e.g. dt")


def _bag_commands(sub: argparse._SubParsersAction, par: dict[str, argparse.ArgumentParser]) -> None:
    bag = _add(sub, "bag", "inspect and replay recorded runs (ros2 bag)", "binform bag info runs/a")
    bsub = bag.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    p = _add(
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
    p = _add(bsub, "info", "files, duration, message counts per topic", "binform bag info runs/a")
    p.add_argument("bag", metavar="DIR_OR_BAG", help="a run directory or its bag directory")
    p = _add(
        bsub,
        "recover",
        "rebuild a bag whose recorder died before closing it (ros2 bag reindex)",
        "binform bag recover runs/a",
    )
    p.add_argument("bag", metavar="DIR_OR_BAG", help="a run directory or its bag directory")
    p = _add(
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


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="binform",
        description="Formation control with "
        "binary information (Jafarian & De Persis): validate, "
        "run, record and analyse.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    parents = _parents()
    _run_commands(sub, parents)
    _analysis_commands(sub, parents)
    _sweep_commands(sub, parents)
    _graph_commands(sub, parents)
    _bag_commands(sub, parents)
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
    return getattr(importlib.import_module(module), function)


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


if __name__ == "__main__":
    sys.exit(main())
