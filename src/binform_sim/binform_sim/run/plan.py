"""The plan of a distributed run: which nodes, which module runs each, what each one knows.

:func:`node_parameters` splits a scenario into one ``ros__parameters`` set per node; each
node gets only what it needs (:meth:`Scenario.agent_config`, :meth:`Scenario.sensor_config`,
:meth:`Scenario.plant_config`), and the recorder, which is outside the loop, gets the topic
list and the scenario text that it writes into the bag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from binform_agent.parameters import to_parameters as agent_parameters
from binform_common import topics
from binform_common.parameters import Flat
from binform_sensor.parameters import to_parameters as sensor_parameters
from binform_sim.plant.config import to_parameters as plant_parameters
from binform_sim.scenario.model import Scenario

PLANT, SENSOR, RECORDER = "plant_sim", "coarse_sensor", "recorder"
MODULES = {
    PLANT: "binform_sim.plant.node",
    SENSOR: "binform_sensor.node",
    RECORDER: "binform_sim.bag.recorder",
}
AGENT_MODULE = "binform_agent.node"
CLASSES = {PLANT: "PlantSimNode", SENSOR: "SensorNode", RECORDER: "RecorderNode"}
AGENT_CLASS = "AgentNode"
CONTAINER_MODULE = "binform_common.ros.container"
# Placement: "per-node" (every node its own process), "single" (one container), or a number
# K of containers; "auto" is per-node up to AUTO_PER_NODE_MAX agents, else AUTO_CONTAINERS
# (benchmarks/scale.py on 2 cores: one container beat two at every N, 1.5-2x recorded).
PLACEMENTS = ("auto", "per-node", "single")
AUTO_PER_NODE_MAX = 10
AUTO_CONTAINERS = 1


@dataclass(frozen=True)
class RunOptions:
    out: Path
    record: bool = True
    timeout_s: float = 30.0
    startup_timeout_s: float = 60.0
    max_lead: int = 200
    domain_id: int | None = None
    localhost_only: bool = True
    transport: str = "udp"  # FASTDDS_BUILTIN_TRANSPORTS=UDPv4 (docs/concepts/lockstep.md:
    # rmw still adds shared memory under localhost-only discovery); shm: Fast DDS's default
    quiet: bool = False
    placement: str = "auto"  # see PLACEMENTS; or a number of containers
    # A command to start a process with, by process name (node or container_k), like the
    # prefix of a ROS 2 launch Node: e.g. ["ip", "netns", "exec", "host_2"], or a debugger.
    prefixes: dict[str, list[str]] = field(default_factory=dict)
    static_peers: str = ""  # ROS_STATIC_PEERS: discovery by unicast where multicast is absent
    compression: str = "zstd"  # MCAP chunk compression of the bag: zstd, lz4 or none
    view_port: int | None = None  # serve a live view (binform_sim.view) on this port
    mode: str = "lockstep"  # or "realtime": every node on its own timer (scenario.realtime)
    analyze: bool = True  # metrics, report and figures at the end (else: `binform analyze DIR`)
    pace: float = 0.0  # lockstep: at most this many simulated seconds per wall second (0: none)
    in_process: bool = True  # a container's nodes exchange messages in-process, not over DDS
    # The ROS namespace of every node and topic of the run ("/": the root; "team_a":
    # /team_a/agent_1/odom, /team_a/clock): two runs in two namespaces share a domain.
    namespace: str = topics.ROOT

    def __post_init__(self) -> None:
        object.__setattr__(self, "namespace", topics.full_namespace(self.namespace))


def step_topics(s: Scenario) -> list[tuple[str, str]]:
    """Every topic that carries one message per step, with its type, in a stable order."""
    out = [(topics.CLOCK, topics.CLOCK_TYPE)]
    for i in range(1, s.n + 1):
        out += [
            (topics.odom(i), topics.ODOM_TYPE),
            (topics.velocity_error(i), topics.VECTOR_TYPE),
            (topics.cmd_vel(i), topics.TWIST_TYPE),
            (topics.force(i), topics.WRENCH_TYPE),
        ]
        if s.agent_config(i).state_layout():
            out.append((topics.controller_state(i), topics.ARRAY_TYPE))
    out += [(topics.edge_sign(k), topics.VECTOR_TYPE) for k in range(1, s.m + 1)]
    return out


def publisher_of(s: Scenario) -> dict[str, str]:
    """The node that publishes each step topic."""
    out = {topics.CLOCK: PLANT}
    for i in range(1, s.n + 1):
        agent = topics.node_name("agent", i)
        out |= {topics.odom(i): PLANT, topics.velocity_error(i): PLANT}
        out |= {topics.cmd_vel(i): agent, topics.force(i): agent}
        out[topics.controller_state(i)] = agent
    return out | {topics.edge_sign(k): SENSOR for k in range(1, s.m + 1)}


def realtime_topics(s: Scenario) -> list[tuple[str, str]]:
    """What a realtime run records: every step topic, then each timed node's diagnostics."""
    timed = [n for n in node_names(s, record=False)]
    return [*step_topics(s), *((topics.realtime_diagnostics(n), topics.ARRAY_TYPE) for n in timed)]


def node_names(s: Scenario, record: bool) -> list[str]:
    """Every node of a run: the agents, the coarse sensor, the plant sim, the recorder."""
    agents = [topics.node_name("agent", i) for i in range(1, s.n + 1)]
    return [*agents, SENSOR, PLANT, *([RECORDER] if record else [])]


def bag_topics(s: Scenario) -> list[tuple[str, str]]:
    """What a recorded run's bag holds: the scenario (one message), then every step topic."""
    return [(topics.SCENARIO, topics.STRING_TYPE), *step_topics(s)]


def module_of(node: str) -> str:
    """The Python module whose main() runs ``node``."""
    return MODULES.get(node, AGENT_MODULE)


def class_of(node: str) -> str:
    """``module:Class`` of ``node``, as a component container loads it."""
    return f"{module_of(node)}:{CLASSES.get(node, AGENT_CLASS)}"


ALONE_SEPARATOR = "+"
RECORDER_ALIAS = "r"  # "single+r": the recorder alone


def split_placement(placement: str) -> tuple[str, list[str]]:
    """``"single+r+agent_3"`` -> ``("single", ["recorder", "agent_3"])``: the base placement
    and the nodes that each get a process of their own ("r" names the recorder)."""
    base, *alone = placement.split(ALONE_SEPARATOR)
    return base, [RECORDER if name == RECORDER_ALIAS else name for name in alone]


def containers(placement: str, agents: int) -> int | None:
    """How many containers a placement asks for (None: every node its own process)."""
    base, _ = split_placement(placement)
    if base == "auto":
        return None if agents <= AUTO_PER_NODE_MAX else AUTO_CONTAINERS
    if base == "per-node":
        return None
    if base == "single":
        return 1
    if base.isdigit() and int(base) >= 1:
        return int(base)
    raise ValueError(
        f"--placement {placement!r}: use auto, per-node, single or a number >= 1, and after "
        "it +NODE for each node to run alone in its own process (+r: the recorder), e.g. "
        "single+r or single+agent_3"
    )


def check_container_count(
    placement: str, count: int, nodes: list[str], alone: list[str], agents: int
) -> None:
    """ValueError if ``count`` containers are more than the agents they would be dealt: those
    among ``nodes`` (the others are --external) not named after a '+'."""
    named = [n for n in alone if n in nodes and n not in (PLANT, SENSOR, RECORDER)]
    dealt = len([n for n in nodes if n not in (PLANT, SENSOR, RECORDER, *named)])
    if count <= max(1, dealt):
        return
    if named:
        fix = (
            f"give at most {dealt} (each container hosts one of them or more)"
            if dealt
            else "give 1 (or single): the nodes not named share one container"
        )
        which = f"the {dealt} agent(s) not named after a '+'; {fix}"
    else:
        started = f"{dealt} agents" if dealt == agents else f"the {dealt} agents started here"
        which = f"{started}; give at most {max(1, dealt)} (each container hosts one agent or more)"
    raise ValueError(f"--placement {placement!r}: {count} containers for {which}")


def processes(nodes: list[str], placement: str, agents: int) -> dict[str, list[str]]:
    """Process name -> the nodes it hosts, in start order (the plant sim's process last).

    With K containers the agents are dealt round-robin over them; the plant sim and the
    coarse sensor share the first, the recorder joins the last (with K = 1 everything is in
    one process: messages between its nodes never cross a process boundary). Each node named
    after a "+" (e.g. "1+r", "single+agent_3+plant_sim") runs alone in a process of its own,
    named after it: the recorder out of the loop's way, or one node to pause, kill, debug
    (``--prefix``) or move to another host while the others share containers."""
    count = containers(placement, agents)
    base, alone = split_placement(placement)
    if count is not None:
        check_container_count(placement, count, nodes, alone, agents)
    unknown = [name for name in alone if name not in nodes and name != RECORDER]
    if unknown or len(set(alone)) < len(alone):
        problem = f"no node {', '.join(unknown)} in this run" if unknown else "a node twice"
        raise ValueError(
            f"--placement {placement!r}: {problem}; name each node at most once after a "
            f"'+', out of {', '.join(sorted(nodes))} (r: the recorder)"
        )
    if count is None:
        return {node: [node] for node in sorted(nodes, key=lambda n: n == PLANT)}
    apart = [name for name in alone if name in nodes]
    if apart:
        grouped = processes([n for n in nodes if n not in apart], base, agents)
        named = {**{name: [name] for name in apart}, **grouped}
        return dict(sorted(named.items(), key=lambda item: PLANT in item[1]))
    agent_names = [n for n in nodes if n not in (PLANT, SENSOR, RECORDER)]
    groups: list[list[str]] = [[] for _ in range(max(1, min(count, len(agent_names))))]
    for i, name in enumerate(agent_names):
        groups[i % len(groups)].append(name)
    groups[-1] += [n for n in nodes if n == RECORDER]
    groups[0] += [n for n in (SENSOR, PLANT) if n in nodes]
    named = {f"container_{k + 1}": group for k, group in enumerate(groups) if group}
    return dict(sorted(named.items(), key=lambda item: PLANT in item[1]))


def node_parameters(s: Scenario, options: RunOptions, scenario_text: str) -> dict[str, Flat]:
    """The parameters of every node, keyed by node name."""
    if options.mode == "realtime":
        return realtime_parameters(s, options, scenario_text)
    runtime: Flat = {
        "steps": s.steps,
        "dt": float(s.dt),
        "timeout_s": float(options.timeout_s),
        "startup_timeout_s": float(options.startup_timeout_s),
        "recorded": options.record,
        "use_sim_time": False,
    }
    nodes: dict[str, Flat] = {}
    for i in range(1, s.n + 1):
        nodes[topics.node_name("agent", i)] = {**agent_parameters(s.agent_config(i)), **runtime}
    nodes[SENSOR] = {**sensor_parameters(s.sensor_config()), **runtime}
    peers = [*nodes, *([RECORDER] if options.record else [])]
    nodes[PLANT] = {
        **plant_parameters(s.plant_config()),
        **runtime,
        "peers": peers,
        "max_lead": options.max_lead,
        "pace": float(options.pace),
    }
    if options.record:
        nodes[RECORDER] = {**runtime, **recorder_parameters(step_topics(s), options, scenario_text)}
    return nodes


def recorder_parameters(
    recorded: list[tuple[str, str]], options: RunOptions, scenario_text: str
) -> Flat:
    """What the recorder records (topics with their types), where, and the scenario text it
    writes into the bag; the same in both modes."""
    names, types = zip(*recorded)
    return {
        "topics": list(names),
        "types": list(types),
        "bag": str(options.out / "bag"),
        "scenario_yaml": scenario_text,
        "compression": options.compression,
    }


def realtime_parameters(s: Scenario, options: RunOptions, scenario_text: str) -> dict[str, Flat]:
    """The parameters of a realtime run: each node's ``dt`` is its own period (the agents'
    controllers are discretized at the control period, the plant integrates at the plant
    period), ``steps`` the whole periods in the run, ``input_period_s`` how often its inputs
    are sent (what counts as stale), and every node has mode realtime and the real-time
    factor (binform_common.ros.realtime)."""
    rates = s.rates
    plant_dt, odom_dt = 1.0 / rates.plant_rate_hz, 1.0 / rates.odom_rate_hz
    sensor_dt, control_dt = 1.0 / rates.sensor_rate_hz, 1.0 / rates.control_rate_hz
    common: Flat = {
        "timeout_s": float(options.timeout_s),
        "startup_timeout_s": float(options.startup_timeout_s),
        "recorded": options.record,
        "use_sim_time": False,
        "mode": "realtime",
        "real_time_factor": float(rates.real_time_factor),
        "clock_period_s": odom_dt,  # the plant sends /clock with the odometry
    }

    def timing(dt: float, input_dt: float) -> Flat:
        # floor: a node's last tick is at or before the end the plant's /clock reaches
        steps = int(math.floor(s.duration / dt + 1e-9))
        return {**common, "dt": dt, "steps": steps, "input_period_s": input_dt}

    control = replace(s, dt=control_dt)
    nodes: dict[str, Flat] = {}
    for i in range(1, s.n + 1):
        nodes[topics.node_name("agent", i)] = {
            **agent_parameters(control.agent_config(i)),
            **timing(control_dt, max(sensor_dt, odom_dt)),
        }
    sensed = replace(s, dt=sensor_dt)
    nodes[SENSOR] = {**sensor_parameters(sensed.sensor_config()), **timing(sensor_dt, odom_dt)}
    peers = [*nodes, *([RECORDER] if options.record else [])]
    plant = replace(s, dt=plant_dt)
    nodes[PLANT] = {
        **plant_parameters(plant.plant_config()),
        **timing(plant_dt, control_dt),
        "peers": peers,
        "odom_every": rates.odom_every,
        "input_timeout_s": float(rates.command_timeout_s),  # then zero: a base's cmd timeout
    }
    if options.record:
        nodes[RECORDER] = {
            **timing(plant_dt, plant_dt),
            **recorder_parameters(realtime_topics(s), options, scenario_text),
        }
    return nodes
