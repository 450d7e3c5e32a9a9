"""``binform run``: one process per node, a private ROS domain, progress, a complete bag.

The launcher writes one ``ros__parameters`` file per node into DIR/params, starts every
node as its own process in its own session (so that a terminal's Ctrl-C reaches only the
launcher) with PR_SET_PDEATHSIG (so that nothing outlives a killed launcher), follows the
plant sim's progress, and stops everything in order: on success each node exits by itself
after the last step; on Ctrl-C, a failed node or a timeout it sends SIGINT to every node
(the recorder drains and closes the bag), then SIGTERM and SIGKILL to whatever is left.
"""

from __future__ import annotations

import ctypes
import fcntl
import os
import random
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import yaml

from binform_agent.parameters import to_parameters as agent_parameters
from binform_agent.node import state_layout
from binform_agent.controller import AgentController
from binform_common import topics
from binform_common.parameters import Flat, parameters_file
from binform_sensor.parameters import to_parameters as sensor_parameters
from binform_sim.dds_profile import PROFILES_ENV, write_profiles
from binform_sim.plant_parameters import to_parameters as plant_parameters
from binform_sim.scenario import Scenario

DOMAIN_LOCKS = Path(os.environ.get("BINFORM_LOCK_DIR", "/tmp/binform-domains"))
GRACE_S = 10.0
STALL_RESUMED = "stall: resumed after "  # what binform_common.lockstep logs
RECORDER_NICENESS = 10
PR_SET_PDEATHSIG = 1


@dataclass(frozen=True)
class RunOptions:
    out: Path
    record: bool = True
    timeout_s: float = 30.0
    startup_timeout_s: float = 60.0
    max_lead: int = 200
    domain_id: int | None = None
    localhost_only: bool = True
    transport: str = "udp"  # FASTDDS_BUILTIN_TRANSPORTS=UDPv4 (see README: rmw still adds
    # shared memory under localhost-only discovery); shm: Fast DDS's default
    quiet: bool = False


@dataclass
class NodeProcess:
    name: str
    module: str
    params: Path
    log: Path
    process: subprocess.Popen | None = None
    lines: list[str] = field(default_factory=list)


def recorded_topics(s: Scenario) -> list[tuple[str, str]]:
    """Every topic of the run with its type, in a stable order."""
    out = [(topics.SCENARIO, topics.STRING_TYPE), (topics.CLOCK, topics.CLOCK_TYPE)]
    for i in range(1, s.n + 1):
        out += [(topics.odom(i), topics.ODOM_TYPE), (topics.velocity_error(i), topics.VECTOR_TYPE),
                (topics.cmd_vel(i), topics.TWIST_TYPE), (topics.force(i), topics.WRENCH_TYPE)]
        if has_controller_state(s, i):
            out.append((topics.controller_state(i), topics.ARRAY_TYPE))
    out += [(topics.edge_sign(k), topics.VECTOR_TYPE) for k in range(1, s.m + 1)]
    return out


def has_controller_state(s: Scenario, agent: int) -> bool:
    controller = AgentController(s.agent_config(agent))
    return len(state_layout(controller.initial_state())[0]) > 1


def node_parameters(s: Scenario, options: RunOptions, scenario_text: str) -> dict[str, Flat]:
    """The parameters of every node, keyed by node name."""
    runtime: Flat = {"steps": s.steps, "timeout_s": float(options.timeout_s),
                     "startup_timeout_s": float(options.startup_timeout_s),
                     "recorded": options.record, "use_sim_time": False}
    nodes: dict[str, Flat] = {}
    for i in range(1, s.n + 1):
        nodes[topics.node_name("agent", i)] = {**agent_parameters(s.agent_config(i)), **runtime}
    nodes["coarse_sensor"] = {**sensor_parameters(s.sensor_config()), **runtime}
    peers = [*nodes, *(["recorder"] if options.record else [])]
    nodes["plant_sim"] = {**plant_parameters(s.plant_config()), **runtime,
                          "peers": peers, "max_lead": options.max_lead, 
                          "scenario_yaml": scenario_text}
    if options.record:
        names, types = zip(*recorded_topics(s))
        nodes["recorder"] = {**runtime, "topics": list(names),
                             "types": list(types), "bag": str(options.out / "bag")}
    return nodes


MODULES = {"plant_sim": "binform_sim.node", "coarse_sensor": "binform_sensor.node",
           "recorder": "binform_sim.recorder"}


@contextmanager
def claimed_domain(requested: int | None = None) -> Iterator[int]:
    """The ROS_DOMAIN_ID of a run: ``requested`` as given (the caller answers for it), or
    a free one in 1..101 that no other binform run on this machine holds (flock'ed for the
    duration of the ``with`` block)."""
    if requested is not None:
        if not 0 <= requested <= 232:
            raise RuntimeError(f"--domain-id {requested} is outside 0..232")
        yield requested
        return
    DOMAIN_LOCKS.mkdir(parents=True, exist_ok=True)
    for domain in random.sample(range(1, 102), 101):
        handle = open(DOMAIN_LOCKS / f"{domain}.lock", "w")  # noqa: SIM115 - held for the run
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        try:
            yield domain
        finally:
            handle.close()
        return
    raise RuntimeError("no free ROS_DOMAIN_ID in 1..101: every one is held by a binform run")


def ros_environment(domain: int, options: RunOptions, profiles: Path) -> dict[str, str]:
    """The nodes' environment: the run's domain, discovery range, transports and the
    lockstep Fast DDS profile (unless the user set a profiles file of their own)."""
    env = dict(os.environ)
    env.setdefault(PROFILES_ENV, str(profiles))
    env.update({"ROS_DOMAIN_ID": str(domain), "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
                "PYTHONUNBUFFERED": "1"})
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST" if options.localhost_only else "SUBNET"
    if options.transport == "udp":
        env["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
    return env


SHM = Path("/dev/shm")


def _fastdds_segments() -> set[str]:
    try:
        return {f for f in os.listdir(SHM) if f.startswith(("fastrtps_", "sem.fastrtps_"))}
    except OSError:
        return set()


def _mapped_shm() -> set[str]:
    """Names of /dev/shm files some live process has mapped or open."""
    used: set[str] = set()
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/maps") as maps:
                used.update(line.rsplit("/", 1)[-1].strip() for line in maps if "/dev/shm/" in line)
            used.update(os.path.basename(os.readlink(f"/proc/{pid}/fd/{fd}"))
                        for fd in os.listdir(f"/proc/{pid}/fd"))
        except OSError:
            continue
    return used


def stale_segments(before: set[str] = frozenset()) -> list[str]:
    """Fast DDS shared-memory files in /dev/shm, other than ``before``, that no live process
    maps or holds open: what a killed participant leaves behind."""
    return sorted(_fastdds_segments() - before - _mapped_shm())


def remove_stale_segments(before: set[str] = frozenset()) -> list[str]:
    """Remove :func:`stale_segments` (normal exits remove their own); the names removed."""
    removed = []
    for name in stale_segments(before):
        try:
            (SHM / name).unlink()
        except OSError:
            continue
        removed.append(name)
    return removed


def stall_seconds(line: str) -> float | None:
    """How long a stall lasted, from a node's ``stall: resumed after X s`` log line."""
    if STALL_RESUMED not in line:
        return None
    return float(line.rsplit(STALL_RESUMED, 1)[1].split()[0])


def _die_with_parent() -> None:
    """In the child before exec: get SIGTERM when the launcher dies, however it dies."""
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _background() -> None:
    """The recorder is outside the lockstep chain: it takes the CPU the loop leaves idle
    (flow control bounds its lag), instead of delaying every step."""
    _die_with_parent()
    os.nice(RECORDER_NICENESS)


class Launcher:
    """Starts, follows and stops the nodes of one run."""

    def __init__(self, scenario: Scenario, scenario_text: str, options: RunOptions,
                 on_progress: Callable[[int, int], None] | None = None) -> None:
        self.scenario = scenario
        self.options = options
        self.on_progress = on_progress
        self.interrupted = False
        self.nodes: list[NodeProcess] = []
        out = options.out
        (out / "params").mkdir(parents=True, exist_ok=True)
        (out / "logs").mkdir(parents=True, exist_ok=True)
        self.profiles = write_profiles(out / "params" / "fastdds_profiles.xml")
        for name, params in node_parameters(scenario, options, scenario_text).items():
            path = out / "params" / f"{name}.yaml"
            path.write_text(yaml.safe_dump(parameters_file(name, params), sort_keys=False))
            module = MODULES.get(name, "binform_agent.node")
            self.nodes.append(NodeProcess(name, module, path, out / "logs" / f"{name}.log"))
        self.started = self.finished = 0.0
        self.plant_wall_s: float | None = None
        self.steps_done = 0
        self.cpu_s: dict[str, float] = {}
        self.stalls_s: dict[str, list[float]] = {}  # waits over RESCUE_AFTER_S, per node

    def _start(self, node: NodeProcess, env: dict[str, str]) -> None:
        command = [sys.executable, "-m", node.module, "--ros-args", "-r", f"__node:={node.name}",
                   "--params-file", str(node.params)]
        log: IO[str] = open(node.log, "w")  # noqa: SIM115 - closed by the reader thread
        node.process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE,
                                        stderr=subprocess.STDOUT, text=True,
                                        start_new_session=True,
                                        preexec_fn=_background if node.name == "recorder"
                                        else _die_with_parent)
        threading.Thread(target=self._follow, args=(node, log), daemon=True).start()

    def _follow(self, node: NodeProcess, log: IO[str]) -> None:
        assert node.process is not None and node.process.stdout is not None
        with log:
            for line in node.process.stdout:
                log.write(line)
                log.flush()
                node.lines = (node.lines + [line.rstrip()])[-30:]
                if line.startswith("cpu_s "):
                    self.cpu_s[node.name] = float(line.split()[1])
                elif (seconds := stall_seconds(line)) is not None:
                    self.stalls_s.setdefault(node.name, []).append(seconds)
                elif node.name == "plant_sim":
                    self._parse_plant(line)

    def _parse_plant(self, line: str) -> None:
        words = line.split()
        if len(words) == 3 and words[0] == "progress":
            self.steps_done = int(words[1])
            if self.on_progress is not None:
                self.on_progress(int(words[1]), int(words[2]))
        elif len(words) == 3 and words[0] == "finished":
            self.plant_wall_s = float(words[2])

    def _signal_all(self, sig: int) -> None:
        for node in self.nodes:
            if node.process is not None and node.process.poll() is None:
                try:
                    os.killpg(node.process.pid, sig)
                except ProcessLookupError:
                    pass

    def _alive(self) -> list[NodeProcess]:
        return [n for n in self.nodes if n.process is not None and n.process.poll() is None]

    def _wait_all(self, seconds: float) -> bool:
        deadline = time.monotonic() + seconds
        while self._alive() and time.monotonic() < deadline:
            time.sleep(0.05)
        return not self._alive()

    def stop(self) -> None:
        """SIGINT (nodes finish their step, the recorder drains), then SIGTERM, SIGKILL."""
        for sig, wait in ((signal.SIGINT, GRACE_S), (signal.SIGTERM, 3.0),
                          (signal.SIGKILL, 2.0)):
            if not self._alive():
                return
            self._signal_all(sig)
            self._wait_all(wait)

    def run(self, domain: int) -> dict[str, object]:
        """Run to the end (or to the first failure or Ctrl-C); a summary of what happened."""
        env = ros_environment(domain, self.options, self.profiles)
        previous = signal.signal(signal.SIGINT, self._on_interrupt)
        previous_term = signal.signal(signal.SIGTERM, self._on_interrupt)
        self.started = time.monotonic()
        failed: list[str] = []
        plant = next(n for n in self.nodes if n.name == "plant_sim")
        segments_before = _fastdds_segments()
        plant_done_at: float | None = None
        try:
            order = sorted(self.nodes, key=lambda n: n.name == "plant_sim")  # plant last
            for node in order:
                self._start(node, env)
            while not self.interrupted:
                failed = [n.name for n in self.nodes
                          if n.process is not None and n.process.poll() not in (None, 0)]
                if failed or not self._alive():
                    break
                if plant_done_at is None and plant.process.poll() == 0:
                    plant_done_at = time.monotonic()
                # After the last step every node has timeout_s to deliver and exit.
                if plant_done_at is not None and \
                        time.monotonic() - plant_done_at > self.options.timeout_s + GRACE_S:
                    failed = [n.name for n in self._alive()]
                    break
                time.sleep(0.05)
        finally:
            self.stop()
            self.removed_segments = remove_stale_segments(segments_before)
            signal.signal(signal.SIGINT, previous)
            signal.signal(signal.SIGTERM, previous_term)
        self.finished = time.monotonic()
        codes = {n.name: (n.process.returncode if n.process else None) for n in self.nodes}
        return {"domain_id": domain, "exit_codes": codes, "interrupted": self.interrupted,
                "failed": sorted(set(failed) | {k for k, v in codes.items() if v != 0}),
                "wall_time_s": self.finished - self.started, "plant_wall_s": self.plant_wall_s,
                "steps_done": self.steps_done, "cpu_s": dict(sorted(self.cpu_s.items())),
                "removed_shm_segments": len(self.removed_segments),
                "stalls_s": dict(sorted(self.stalls_s.items()))}

    def _on_interrupt(self, signum: int, frame: object) -> None:
        self.interrupted = True

    def tail(self, name: str) -> list[str]:
        return next((n.lines for n in self.nodes if n.name == name), [])
