"""``binform run``: one process per node, a private ROS domain, progress, a complete bag.

The launcher writes one ``ros__parameters`` file per node into DIR/params, starts every
node as its own process in its own session (so that a terminal's Ctrl-C reaches only the
launcher) with PR_SET_PDEATHSIG (so that nothing outlives a killed launcher), follows the
plant sim's progress, and stops everything in order: on success each node exits by itself
after the last step; on Ctrl-C, a failed node or a timeout it sends SIGINT to every node
(the recorder drains and closes the bag), then SIGTERM and SIGKILL to whatever is left.
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml

from binform_common.parameters import parameters_file
from binform_sim.run.dds_profile import write_profiles
from binform_sim.run.environment import ros_environment
from binform_sim.run.plan import (
    CONTAINER_MODULE,
    PLANT,
    RECORDER,
    SENSOR,
    RunOptions,
    class_of,
    module_of,
    node_parameters,
    processes,
)
from binform_sim.run.shm import fastdds_segments, remove_stale_segments
from binform_sim.scenario.model import Scenario

GRACE_S = 10.0
STALL_RESUMED = "stall: resumed after "  # what binform_common.ros.lockstep logs (ROS-free here)
REALTIME_STATS = "realtime_stats "  # what binform_common.ros.realtime prints at the end
RECORDER_NICENESS = 10
REALTIME_NICENESS = -5  # realtime loop processes: scheduled promptly on a busy machine
PR_SET_PDEATHSIG = 1


@dataclass
class NodeProcess:
    """One process of a run: a node on its own, or a container hosting several."""

    name: str
    nodes: list[str]
    command: list[str]
    log: Path
    process: subprocess.Popen | None = None
    lines: list[str] = field(default_factory=list)

    @property
    def label(self) -> str:
        """How messages name it: the node, or the container and what it hosts."""
        return self.name if self.nodes == [self.name] else f"{self.name} ({', '.join(self.nodes)})"


def process_command(name: str, nodes: list[str], params: dict[str, Path]) -> list[str]:
    """A node as its own executable, or a component container hosting ``nodes``."""
    if nodes == [name]:
        return [
            sys.executable,
            "-m",
            module_of(name),
            "--ros-args",
            "-r",
            f"__node:={name}",
            "--params-file",
            str(params[name]),
        ]
    hosted = [arg for node in nodes for arg in ("--node", class_of(node), node, str(params[node]))]
    return [sys.executable, "-m", CONTAINER_MODULE, "--name", name, *hosted]


def stall_seconds(line: str) -> float | None:
    """How long a stall lasted, from a node's ``stall: resumed after X s`` log line."""
    if STALL_RESUMED not in line:
        return None
    return float(line.rsplit(STALL_RESUMED, 1)[1].split()[0])


def _die_with_parent() -> None:
    """In the child before exec: get SIGTERM when the launcher dies, however it dies."""
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _prompt() -> None:
    """Realtime mode: the loop's processes (plant sim, sensor, agents) ask for a higher
    priority, as a robot's control processes do, so that a busy machine delays their ticks
    less; without the permission (not root) they run at the normal priority."""
    _die_with_parent()
    with contextlib.suppress(OSError):
        os.nice(REALTIME_NICENESS)


def _background() -> None:
    """The recorder is outside the lockstep chain: it takes the CPU the loop leaves idle
    (flow control bounds its lag), instead of delaying every step."""
    _die_with_parent()
    os.nice(RECORDER_NICENESS)


class Launcher:
    """Starts, follows and stops the nodes of one run."""

    def __init__(
        self,
        scenario: Scenario,
        scenario_text: str,
        options: RunOptions,
        on_progress: Callable[[int, int], None] | None = None,
    ) -> None:
        self.scenario = scenario
        self.options = options
        self.on_progress = on_progress
        self.interrupted = False
        self.nodes: list[NodeProcess] = []
        out = options.out
        (out / "params").mkdir(parents=True, exist_ok=True)
        (out / "logs").mkdir(parents=True, exist_ok=True)
        self.profiles = write_profiles(out / "params" / "fastdds_profiles.xml")
        files: dict[str, Path] = {}
        for name, params in node_parameters(scenario, options, scenario_text).items():
            files[name] = out / "params" / f"{name}.yaml"
            files[name].write_text(yaml.safe_dump(parameters_file(name, params), sort_keys=False))
        self.placement = processes(list(files), options.placement, scenario.n)
        for name, hosted in self.placement.items():
            command = options.prefixes.get(name, []) + process_command(name, hosted, files)
            self.nodes.append(NodeProcess(name, hosted, command, out / "logs" / f"{name}.log"))
        self.started = self.finished = 0.0
        self.plant_wall_s: float | None = None
        self.startup_s: float | None = None
        self.steps_done = 0
        self.cpu_s: dict[str, float] = {}
        self.rss_mb: dict[str, float] = {}  # peak resident memory per process
        self.stalls_s: dict[str, list[float]] = {}  # waits over RESCUE_AFTER_S, per node
        self.realtime: dict[str, Any] = {}  # realtime mode: each timed node's statistics

    def _start(self, node: NodeProcess, env: dict[str, str]) -> None:
        command = node.command
        log: IO[str] = open(node.log, "w")  # noqa: SIM115 - closed by the reader thread
        node.process = subprocess.Popen(
            command,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
            preexec_fn=self._preexec(node),
        )
        threading.Thread(target=self._follow, args=(node, log), daemon=True).start()

    def _preexec(self, node: NodeProcess) -> Callable[[], None]:
        """What a process runs before exec: niceness by its role, death with the launcher."""
        if node.nodes == [RECORDER]:
            return _background
        if self.options.mode == "realtime" and RECORDER not in node.nodes:
            return _prompt
        return _die_with_parent

    def _follow(self, node: NodeProcess, log: IO[str]) -> None:
        assert node.process is not None and node.process.stdout is not None
        with log:
            for line in node.process.stdout:
                log.write(line)
                log.flush()
                node.lines = (node.lines + [line.rstrip()])[-30:]
                if line.startswith("cpu_s "):
                    self.cpu_s[node.name] = float(line.split()[1])
                elif line.startswith("maxrss_kb "):
                    self.rss_mb[node.name] = int(line.split()[1]) / 1024
                elif line.startswith(REALTIME_STATS):
                    with contextlib.suppress(ValueError):
                        self.realtime.update(json.loads(line[len(REALTIME_STATS) :]))
                elif (seconds := stall_seconds(line)) is not None:
                    self.stalls_s.setdefault(node.name, []).append(seconds)
                elif PLANT in node.nodes:
                    self._parse_plant(line)

    def _parse_plant(self, line: str) -> None:
        words = line.split()
        if len(words) == 3 and words[0] == "progress":
            self.steps_done = int(words[1])
            if self.on_progress is not None:
                self.on_progress(int(words[1]), int(words[2]))
        elif len(words) == 3 and words[0] == "finished":
            self.plant_wall_s = float(words[2])
        elif len(words) == 2 and words[0] == "started":
            self.startup_s = time.monotonic() - self.started  # spawn, discover, all ready

    def may_leave(self, node: NodeProcess) -> bool:
        """Realtime mode: a process of agents only may die (or be killed and started again
        by the user) without ending the run; the plant holds its last commands."""
        return self.options.mode == "realtime" and all(
            n not in (PLANT, SENSOR, RECORDER) for n in node.nodes
        )

    def _signal_all(self, sig: int) -> None:
        for node in self.nodes:
            if node.process is not None and node.process.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(node.process.pid, sig)

    def _alive(self) -> list[NodeProcess]:
        return [n for n in self.nodes if n.process is not None and n.process.poll() is None]

    def _wait_all(self, seconds: float) -> bool:
        deadline = time.monotonic() + seconds
        while self._alive() and time.monotonic() < deadline:
            time.sleep(0.05)
        return not self._alive()

    def stop(self) -> None:
        """SIGINT (nodes finish their step, the recorder drains), then SIGTERM, SIGKILL."""
        for sig, wait in ((signal.SIGINT, GRACE_S), (signal.SIGTERM, 3.0), (signal.SIGKILL, 2.0)):
            if not self._alive():
                return
            self._signal_all(sig)
            self._wait_all(wait)

    def run(self, domain: int) -> dict[str, Any]:
        """Run to the end (or to the first failure or Ctrl-C); a summary of what happened."""
        env = ros_environment(domain, self.options, self.profiles)
        previous = signal.signal(signal.SIGINT, self._on_interrupt)
        previous_term = signal.signal(signal.SIGTERM, self._on_interrupt)
        self.started = time.monotonic()
        failed: list[str] = []
        plant = next(n for n in self.nodes if PLANT in n.nodes)
        segments_before = fastdds_segments()
        plant_done_at: float | None = None
        try:
            for node in self.nodes:  # the plant sim's process last (run.plan.processes)
                self._start(node, env)
            while not self.interrupted:
                failed = [
                    n.name
                    for n in self.nodes
                    if n.process is not None
                    and n.process.poll() not in (None, 0)
                    and not self.may_leave(n)
                ]
                if failed or not self._alive():
                    break
                if plant_done_at is None and plant.process and plant.process.poll() == 0:
                    plant_done_at = time.monotonic()
                # After the last step every node has timeout_s to deliver and exit.
                if (
                    plant_done_at is not None
                    and time.monotonic() - plant_done_at > self.options.timeout_s + GRACE_S
                ):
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
        departed = {n.name for n in self.nodes if self.may_leave(n) and codes[n.name] != 0}
        failed = [name for name in failed if name not in departed]
        return {
            "domain_id": domain,
            "placement": self.placement,
            "exit_codes": codes,
            "interrupted": self.interrupted,
            "failed": sorted(set(failed) | {k for k, v in codes.items() if v != 0} - departed),
            **({"departed": sorted(departed)} if self.options.mode == "realtime" else {}),
            "wall_time_s": self.finished - self.started,
            "startup_s": self.startup_s,
            "plant_wall_s": self.plant_wall_s,
            "steps_done": self.steps_done,
            "cpu_s": dict(sorted(self.cpu_s.items())),
            "peak_rss_mb": dict(sorted(self.rss_mb.items())),
            "removed_shm_segments": len(self.removed_segments),
            "stalls_s": dict(sorted(self.stalls_s.items())),
            **({"realtime": dict(sorted(self.realtime.items()))} if self.realtime else {}),
        }

    def _on_interrupt(self, signum: int, frame: object) -> None:
        self.interrupted = True

    def tail(self, name: str) -> list[str]:
        return next((n.lines for n in self.nodes if n.name == name), [])

    def label(self, name: str) -> str:
        return next((n.label for n in self.nodes if n.name == name), name)
