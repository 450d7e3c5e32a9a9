"""Benchmark: the steps/s that rclpy + Fast DDS allow for binform's message pattern at all.

Runs the lockstep message pattern of a scenario with the same processes, topics, types,
QoS, message sizes, raw subscriptions, EventsExecutor and Fast DDS profile as `binform run`,
but with no math and a recorder that discards: plant -> N odometry, N velocity errors and
/clock; sensor (once it holds N poses) -> M signs; agent i (once it holds its signs, its
velocity error and /clock) -> cmd_vel, force and, where the real agent has one, its
controller state; plant (once it holds 2 N commands) -> next step. Prints that floor next to
`binform run` of the same scenario measured in the same invocation, with and without the
recorder. The difference is what binform's own code costs; the floor is what no change to
binform's nodes can beat on this machine.

    .venv/bin/python benchmarks/transport_floor.py [--duration 4] [--repeat 2]
        [--per-process] [SCENARIO]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from binform_sim.testing import (
    binform_run,
    cpu_seconds,
)

ROOT = Path(__file__).resolve().parent.parent


# -- one process of the pattern ----------------------------------------------------------
def serve(roles: list[str], scenario_path: Path, steps: int, record: bool) -> None:
    """The pattern's nodes ``roles`` in one process (one context, one EventsExecutor), as
    binform places them: one role per process, or several (a component container)."""
    import rclpy
    from geometry_msgs.msg import TwistStamped, Vector3Stamped, WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.executors import ExternalShutdownException
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rclpy.task import Future
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64MultiArray, String

    from binform_common import topics, wire
    from binform_common.ros.message_types import message_class
    from binform_common.ros.qos import LATCHED_QOS, STEP_QOS
    from binform_sim.run.plan import step_topics
    from binform_sim.scenario import load_scenario

    s = load_scenario(scenario_path)
    rclpy.init()
    executor = EventsExecutor()
    vector = wire.vector3_stamped(topics.WORLD_FRAME).encode(1, 0, (1.0, -1.0, 0.0))
    twist = wire.twist_stamped(topics.WORLD_FRAME).encode(1, 0, (0.0,) * 6)
    odom = wire.OdometryCodec(topics.WORLD_FRAME, "agent_1").encode(1, 0, (0.0,) * 3, (0.0,) * 3)
    state = wire.Float64ArrayCodec(["eta", "stamp"], [s.p, 1]).encode((0.0,) * (s.p + 1))
    clock = wire.ClockCodec().encode(1, 0)
    recorders = 1 if record else 0
    expected: list[tuple] = []
    finished = Future()  # as binform's nodes do, callbacks run inside the executor's loop
    plant: dict[str, object] = {}

    def setup(role: str) -> Node:
        node = Node(role, enable_rosout=False, start_parameter_services=False)
        executor.add_node(node)
        count = {"got": 0, "k": 0}

        def publisher(msg_type: type, topic: str, subscribers: int):
            pub = node.create_publisher(msg_type, topic, STEP_QOS)
            expected.append((pub, subscribers))
            return pub

        def subscribe(msg_type: type, topic: str, on_message) -> None:
            node.create_subscription(msg_type, topic, on_message, STEP_QOS, raw=True)

        def every(needed: int, act) -> callable:
            """A callback that calls act() once ``needed`` messages of the step are in."""

            def on_message(_data: bytes) -> None:
                count["got"] += 1
                if count["got"] == needed:
                    count["got"] = 0
                    act()
                    count["k"] += 1

            return on_message

        if role == "plant_sim":
            clock_pub = publisher(Clock, topics.CLOCK, s.n + 1 + recorders)
            odoms = [publisher(Odometry, topics.odom(i), 1 + recorders) for i in range(1, s.n + 1)]
            ys = [
                publisher(Vector3Stamped, topics.velocity_error(i), 1 + recorders)
                for i in range(1, s.n + 1)
            ]

            def publish_step() -> None:
                for pub in odoms:
                    pub.publish(odom)
                for pub in ys:
                    pub.publish(vector)
                clock_pub.publish(clock)

            def next_step() -> None:
                if count["k"] + 1 < steps:
                    publish_step()
                else:
                    finished.set_result(True)

            on_command = every(2 * s.n, next_step)
            for i in range(1, s.n + 1):
                subscribe(TwistStamped, topics.cmd_vel(i), on_command)
                subscribe(WrenchStamped, topics.force(i), on_command)
            plant.update(count=count, publish_step=publish_step, node=node)
        elif role == "coarse_sensor":
            signs = [
                publisher(Vector3Stamped, topics.edge_sign(k), 2 + recorders)
                for k in range(1, s.m + 1)
            ]
            on_odom = every(s.n, lambda: [pub.publish(vector) for pub in signs])
            for i in range(1, s.n + 1):
                subscribe(Odometry, topics.odom(i), on_odom)
            subscribe(Clock, topics.CLOCK, lambda _d: None)
        elif role == "recorder":
            for topic, type_name in step_topics(s):  # as binform's recorder subscribes
                subscribe(message_class(type_name), topic, lambda _d: None)
        else:
            i = int(role.split("_")[1])
            edges = [k for k, (head, tail) in enumerate(s.edges, 1) if i in (head, tail)]
            cmd = publisher(TwistStamped, topics.cmd_vel(i), 1 + recorders)
            force = publisher(WrenchStamped, topics.force(i), 1 + recorders)
            extra = (
                [publisher(Float64MultiArray, topics.controller_state(i), recorders)]
                if s.agent_config(i).state_layout() and record
                else []
            )

            def command() -> None:
                cmd.publish(twist)
                force.publish(twist)
                for pub in extra:
                    pub.publish(state)

            on_input = every(len(edges) + 2, command)
            for k in edges:
                subscribe(Vector3Stamped, topics.edge_sign(k), on_input)
            subscribe(Vector3Stamped, topics.velocity_error(i), on_input)
            subscribe(Clock, topics.CLOCK, on_input)
        return node

    nodes = [setup(role) for role in roles]
    readies = [node.create_publisher(String, "/floor/ready", LATCHED_QOS) for node in nodes]
    try:
        while any(p.get_subscription_count() < n for p, n in expected):
            executor.spin_once(timeout_sec=0.05)
        for role, ready in zip(roles, readies):
            ready.publish(String(data=role))
        if not plant:
            while True:  # until the benchmark terminates this process
                executor.spin_until_future_complete(finished, timeout_sec=0.5)
        peers: set[str] = set()
        plant["node"].create_subscription(  # type: ignore[attr-defined]
            String, "/floor/ready", lambda m: peers.add(m.data), LATCHED_QOS
        )
        while len(peers) < s.n + 2 + recorders:  # every node matched, the plant too
            executor.spin_once(timeout_sec=0.05)
        started = time.monotonic()
        plant["publish_step"]()  # type: ignore[operator]
        count = plant["count"]
        while count["k"] < steps:  # type: ignore[index]
            executor.spin_until_future_complete(finished, timeout_sec=0.5)
        print(
            f"rate {steps / (time.monotonic() - started):.1f} cpu_s {time.process_time():.3f}",
            flush=True,
        )
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        rclpy.try_shutdown()


# -- the benchmark -------------------------------------------------------------------------
def print_cpu(what: str, cpu_s: dict[str, float], steps: int) -> None:
    print(
        f"    {what} CPU ms/step: "
        + ", ".join(f"{name} {1e3 * c / steps:.2f}" for name, c in sorted(cpu_s.items()))
    )


def floor_rate(
    scenario: Path,
    steps: int,
    record: bool,
    env: dict[str, str],
    per_process: bool,
    placement: str = "per-node",
) -> tuple[float, float]:
    """(steps/s, CPU ms per step summed over the processes) of the bare pattern, its nodes
    placed in processes as `binform run --placement` places them."""
    from binform_sim.run.plan import PLANT, processes
    from binform_sim.scenario import load_scenario

    s = load_scenario(scenario)
    names = [f"agent_{i}" for i in range(1, s.n + 1)] + ["coarse_sensor", PLANT]
    names += ["recorder"] if record else []
    placed = processes(names, placement, s.n)
    base = [sys.executable, __file__, "--serve", "--steps", str(steps), str(scenario)]
    base += ["--record"] if record else []
    others = {p: roles for p, roles in placed.items() if PLANT not in roles}
    (plant_roles,) = [roles for roles in placed.values() if PLANT in roles]
    procs = {
        p: subprocess.Popen([*base, "--role", ",".join(roles)], env=env, stdout=subprocess.DEVNULL)
        for p, roles in others.items()
    }
    try:
        plant = subprocess.run(
            [*base, "--role", ",".join(plant_roles)],
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
            check=False,
        )
        per_process_cpu = {p: cpu_seconds(proc.pid) for p, proc in procs.items()}
    finally:
        for proc in procs.values():
            proc.terminate()
        for proc in procs.values():
            proc.wait(timeout=10)
    words = plant.stdout.split()
    if not words or words[0] != "rate":
        raise RuntimeError(f"the floor's plant printed no rate:\n{plant.stdout}{plant.stderr}")
    per_process_cpu[",".join(plant_roles)] = float(words[3])
    if per_process:
        print_cpu("floor", per_process_cpu, steps)
    return float(words[1]), 1e3 * sum(per_process_cpu.values()) / steps


def binform_rate(
    scenario: Path, out: Path, record: bool, domain: int, per_process: bool
) -> tuple[float, float]:
    """(steps/s, CPU ms per step summed over the nodes) of `binform run`."""
    run = binform_run(
        scenario, out, "--domain-id", str(domain), *([] if record else ["--no-record"])
    )
    if per_process:
        print_cpu("binform run", run.cpu_s, run.steps_done)
    return run.steps_per_s, 1e3 * sum(run.cpu_s.values()) / run.steps_done


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "scenario", nargs="?", default=str(ROOT / "config/paper/a_leader_only.yaml")
    )
    parser.add_argument("--duration", type=float, default=4.0, help="simulated seconds")
    parser.add_argument("--repeat", type=int, default=2, help="alternating repetitions")
    parser.add_argument(
        "--per-process", action="store_true", help="print every process's CPU time per step too"
    )
    parser.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--role", help=argparse.SUPPRESS)
    parser.add_argument("--steps", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--record", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        serve(args.role.split(","), Path(args.scenario), args.steps, args.record)
        return

    from binform_sim.run.dds_profile import write_profiles
    from binform_sim.run.domains import claimed_domain
    from binform_sim.run.environment import ros_environment
    from binform_sim.run.plan import RunOptions

    with tempfile.TemporaryDirectory() as tmp, claimed_domain() as domain:
        doc = yaml.safe_load(Path(args.scenario).read_text())
        doc["time"]["duration"] = args.duration
        scenario = Path(tmp) / "scenario.yaml"
        scenario.write_text(yaml.safe_dump(doc))
        steps = round(args.duration / float(doc["time"]["dt"]))
        env = ros_environment(
            domain, RunOptions(out=Path(tmp)), write_profiles(Path(tmp) / "profiles.xml")
        )
        rates: dict[str, list[tuple[float, float]]] = {}
        for _ in range(args.repeat):
            for record in (False, True):
                kind = "recorded" if record else "no recorder"
                rates.setdefault(f"floor, {kind}", []).append(
                    floor_rate(scenario, steps, record, env, args.per_process)
                )
                rates.setdefault(f"binform run, {kind}", []).append(
                    binform_rate(scenario, Path(tmp) / "run", record, domain, args.per_process)
                )
        print(
            f"{doc['name']}: {steps} steps; per repetition steps/s (CPU ms per step, all "
            f"processes, start-up included)"
        )
        for name, values in rates.items():
            shown = "  ".join(f"{rate:5.0f} ({cpu:4.2f})" for rate, cpu in values)
            print(f"  {name:<24} {shown}   best {max(r for r, _ in values):5.0f}")


if __name__ == "__main__":
    main()
