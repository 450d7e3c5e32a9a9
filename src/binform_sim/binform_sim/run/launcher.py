"""``binform run``: one process per node, a private ROS domain, progress, a complete bag.

The launcher writes one ``ros__parameters`` file per node into DIR/params, starts every
process in a process group of its own (so that a terminal's Ctrl-C reaches only the
launcher), in the launcher's session (so that the run weighs one program), with
PR_SET_PDEATHSIG (so that nothing outlives a killed launcher) and, in lockstep, as a batch
job (binform_sim.run.node_process); it follows the plant sim's progress, and stops
everything in order: on success each node exits by itself after the last step; on Ctrl-C,
a failed node or a timeout it sends SIGINT to every node (the recorder drains and closes
the bag), then SIGTERM and SIGKILL to whatever is left."""

from __future__ import annotations

import contextlib
import dataclasses
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from binform_sim.run.description import LaunchDescription
from binform_sim.run.environment import ros_environment
from binform_sim.run.node_process import NodeProcess, before_exec
from binform_sim.run.plan import PLANT, RECORDER, SENSOR, publisher_of
from binform_sim.run.planner import added_processes, loop_processes, view_process, write_run_files
from binform_sim.run.realtime_report import realtime_summary
from binform_sim.run.shm import SegmentUse, remove_stale_segments
from binform_sim.run.stalls import awaited, stall_causes
from binform_sim.run.summary import RunSummary

GRACE_S = 10.0


class Launcher:
    """Starts, follows and stops the nodes of one run."""

    def __init__(self, description: LaunchDescription) -> None:
        self.description = description
        self.scenario = scenario = description.scenario
        self.options = description.options
        # (samples done, samples) from each progress line of the plant sim, once set
        self.on_progress: Callable[[int, int], None] | None = None
        self.interrupted = False
        planned = write_run_files(description)
        self.profiles, self.files = planned.profiles, planned.parameters
        self.placement = description.placement()
        # the loop's processes (the plant sim's last); added nodes, outside the loop
        self.nodes = loop_processes(description, self.placement, self.files)
        self.extras = added_processes(description, self.files)
        self.external = [spec for spec in description.nodes.values() if spec.external]
        # added nodes that step 0 waits for (LaunchDescription.add_node, awaited)
        self.awaited = set(description.nodes[PLANT].parameters.get("observers", []))
        # The live view is outside the lockstep (no peer of the plant sim, nobody waits for
        # it): started first, so that a client can connect before the run, it subscribes to
        # nothing until every node is ready (SIGUSR1; so it cannot take a place in anyone's
        # start-up barrier), and it is stopped after the run.
        self.view = view_process(description)
        self._view_released = False
        self._view_announced = False
        self.started = self.finished = 0.0
        self.plant_wall_s: float | None = None
        self.startup_s: float | None = None
        self.steps_done = 0
        self.cpu_s: dict[str, float] = {}
        self.rss_mb: dict[str, float] = {}  # peak resident memory per process
        self.stalls_s: dict[str, list[float]] = {}  # waits over RESCUE_AFTER_S, per node
        self.realtime: dict[str, Any] = {}  # realtime mode: each timed node's statistics
        self.log_errors: set[str] = set()  # nodes whose log could not be written
        self.unwritable: dict[str, Any] | None = None  # the bag the recorder could not write
        self.killed: list[str] = []  # processes that a stop had to SIGKILL (they did not stop)
        self.publisher_of = publisher_of(scenario)
        self.waits: dict[str, set[str]] = {}  # stalled node -> the nodes it waited on
        self.not_running_s: dict[str, list[float]] = {}  # a process paused or starved

    def _start(self, node: NodeProcess, env: dict[str, str]) -> None:
        command = node.command
        log: IO[str] = open(node.log, "w")  # noqa: SIM115 - closed by the reader thread
        node.process = subprocess.Popen(
            command,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            # a process group of its own, so that a terminal's Ctrl-C reaches only the
            # launcher; in the launcher's session, so that where the kernel schedules by
            # session (autogroup) the run weighs one program (docs/concepts/lockstep.md,
            # "Processes")
            process_group=0,
            preexec_fn=self._preexec(node),
        )
        node.follower = threading.Thread(target=self._follow, args=(node, log), daemon=True)
        node.follower.start()

    def _preexec(self, node: NodeProcess) -> Callable[[], None]:
        # the loop's own processes take a stop at any moment of their start (node_process)
        guarded = node.name in self.placement and node.name not in self.options.prefixes
        return before_exec(node.nodes, self.options.mode, guarded)

    def _follow(self, node: NodeProcess, log: IO[str]) -> None:
        assert node.process is not None and node.process.stdout is not None
        with log:
            for line in node.process.stdout:
                if not log.closed:
                    try:
                        log.write(line)
                        log.flush()
                    except OSError:  # a full disk: keep reading (the node must not block)
                        self.log_errors.add(node.name)
                        with contextlib.suppress(OSError):
                            log.close()
                if (report := node.take(line)) is not None:
                    with contextlib.suppress(KeyError, TypeError, ValueError):  # not ours
                        self._take(node, report)

    def _take(self, node: NodeProcess, report: dict[str, Any]) -> None:
        """One report of a process (binform_common.reports) into what run.json says."""
        kind = report["kind"]
        if kind == "closing":
            node.decided = int(report["code"])
        elif kind == "resources":
            node.closed = True
            self.cpu_s[node.name] = float(report["cpu_s"])
            self.rss_mb[node.name] = int(report["maxrss_kb"]) / 1024
        elif kind == "realtime":
            self.realtime.update(report["nodes"])
        elif kind == "unwritable":  # the recorder's: a full disk (files.cannot_write says it)
            self.unwritable = {k: report[k] for k in ("file", "errno", "error")}
        elif kind == "resumed":
            self.stalls_s.setdefault(node.name, []).append(float(report["seconds"]))
        elif kind == "not_running":
            self.not_running_s.setdefault(node.name, []).append(float(report["seconds"]))
        elif kind == "stall":
            waited = awaited(report["topics"], self.publisher_of) - set(node.nodes)
            for waiter in node.nodes:
                self.waits.setdefault(waiter, set()).update(waited)
        elif PLANT not in node.nodes:
            return
        elif kind == "progress":
            self.steps_done = int(report["done"])
            if self.on_progress is not None:
                self.on_progress(self.steps_done, int(report["total"]))
        elif kind == "finished":
            self.plant_wall_s = float(report["wall_s"])
        elif kind == "started":
            self.startup_s = time.monotonic() - self.started  # spawn, discover, all ready

    def _gone_before_start(self) -> list[str]:
        """Added nodes that step 0 waits for but that ended before it: the run cannot start."""
        if self.startup_s is not None:
            return []
        return [n.name for n in self.extras if n.name in self.awaited and n.exit_code() is not None]

    def may_leave(self, node: NodeProcess) -> bool:
        """Realtime mode: a process of agents only may die (or be killed and started again
        by the user) without ending the run; the plant holds its last commands."""
        return self.options.mode == "realtime" and all(
            n not in (PLANT, SENSOR, RECORDER) for n in node.nodes
        )

    @staticmethod
    def _alive(group: list[NodeProcess]) -> list[NodeProcess]:
        return [n for n in group if n.process is not None and n.process.poll() is None]

    def stop(self, group: list[NodeProcess] | None = None) -> None:
        """SIGINT (nodes finish their step, the recorder drains), then SIGTERM, SIGKILL."""
        group = self.nodes if group is None else group
        for sig, wait in ((signal.SIGINT, GRACE_S), (signal.SIGTERM, 3.0), (signal.SIGKILL, 2.0)):
            for node in self._alive(group):
                node.stopped = True
                if sig == signal.SIGKILL:
                    self.killed.append(node.name)
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(node.process.pid, sig)  # type: ignore[union-attr]
            deadline = time.monotonic() + wait
            while self._alive(group) and time.monotonic() < deadline:
                time.sleep(0.05)
            if not self._alive(group):
                return

    def external_commands(self, env: dict[str, str]) -> list[tuple[str, Path]]:
        """For each external node: a script DIR/params/start_<name>.sh with its exact
        command and the run's environment (what differs from the caller's)."""
        out = []
        for spec in self.external:
            script = self.options.out / "params" / f"start_{spec.name}.sh"
            changed = {k: v for k, v in env.items() if os.environ.get(k) != v}
            exports = "".join(f"export {k}={shlex.quote(v)}\n" for k, v in sorted(changed.items()))
            command = shlex.join(spec.argv(self.files[spec.name], self.options.namespace))
            header = f"#!/bin/sh\n# {spec.name} of the run in {self.options.out}\n"
            script.write_text(f"{header}{exports}exec {command}\n")
            script.chmod(0o755)
            out.append((spec.name, script))
        return out

    def run(self, domain: int) -> RunSummary:
        """Run to the end (or to the first failure or Ctrl-C); a summary of what happened."""
        env = ros_environment(domain, self.options, self.profiles)
        previous = signal.signal(signal.SIGINT, self._on_interrupt)
        previous_term = signal.signal(signal.SIGTERM, self._on_interrupt)
        self.started = time.monotonic()
        failed: list[str] = []
        segments = SegmentUse()
        try:
            self._start_all(env)
            failed = self._watch(segments)
        finally:
            segments.sample(float("inf"))  # what the nodes still alive map
            self.stop(self.nodes)
            self.stop(self.extras)
            view_code = self.view.stop() if self.view is not None else None
            self.removed_segments = remove_stale_segments(within=segments.seen)
            signal.signal(signal.SIGINT, previous)
            signal.signal(signal.SIGTERM, previous_term)
        self.finished = time.monotonic()
        return self._summary(domain, failed, view_code)

    def _start_all(self, env: dict[str, str]) -> None:
        """The view, the added nodes, the word on nodes started by hand, then the loop's
        processes (the plant sim's last: run.plan.processes)."""
        if self.view is not None:
            self.view.launch(env)
        for extra in self.extras:  # outside the loop, so first (step 0 waits for them)
            self._start(extra, env)
        for name, script in self.external_commands(env):
            print(
                f"start {name} yourself (the run waits {self.options.startup_timeout_s:g} "
                f"s for it): sh {script}",
                file=sys.stderr,
                flush=True,
            )
        for node in self.nodes:
            if self.interrupted:  # Ctrl-C while starting: start no more
                return
            self._start(node, env)

    def _watch(self, segments: SegmentUse) -> list[str]:
        """Until every process ended, one failed, or Ctrl-C: the processes that failed (or,
        timeout_s after the plant sim's last step, those still running)."""
        plant = next((n for n in self.nodes if PLANT in n.nodes), None)
        plant_done_at: float | None = None
        while not self.interrupted:
            failed = [
                n.name
                for n in self.nodes
                if n.exit_code() not in (None, 0) and not self.may_leave(n)
            ] + self._gone_before_start()
            if failed or not self._alive(self.nodes):
                return failed
            self._follow_view()
            segments.sample(time.monotonic())
            if plant_done_at is None and plant and plant.exit_code() == 0:
                plant_done_at = time.monotonic()
            # After the last step every node has timeout_s to deliver and exit.
            if (
                plant_done_at is not None
                and time.monotonic() - plant_done_at > self.options.timeout_s + GRACE_S
            ):
                return [n.name for n in self._alive(self.nodes)]
            time.sleep(0.05)
        return []

    def _summary(self, domain: int, failed: list[str], view_code: int | None) -> RunSummary:
        """What happened, for run.json: what ran, exit codes, failures, times, CPU, memory,
        stalls (a realtime run also its rates)."""
        codes = {n.name: (n.process.returncode if n.process else None) for n in self.nodes}
        ended = {n.name: n.exit_code() for n in self.nodes}  # a hung teardown's decided code
        departed = {n.name for n in self.nodes if self.may_leave(n) and ended[n.name] != 0}
        # the user's Ctrl-C or SIGTERM stopped them (or came before they started): not failed
        stopped = {n.name for n in self.nodes if self.interrupted and n.ended_by_stop()}
        departed |= stopped
        failed = [name for name in failed if name not in departed]
        scenario, realtime = self.scenario, self.options.mode == "realtime"
        summary = RunSummary(
            kind="distributed",
            scenario=scenario.name,
            dt=scenario.dt,
            duration=scenario.duration,
            steps=scenario.steps,
            changes=list(self.description.changes),
            domain_id=domain,
            namespace=self.options.namespace,
            placement=self.placement,
            pace=self.options.pace or None,
            exit_codes=codes,
            external=[spec.name for spec in self.external],
            added_nodes_exit_codes={
                n.name: (n.process.returncode if n.process else None) for n in self.extras
            },
            interrupted=self.interrupted,
            failed=sorted(set(failed) | {k for k, v in ended.items() if v != 0} - departed),
            teardown_hung=sorted(n.name for n in self.nodes if n.teardown_hung()),
            killed_after_stop=sorted(self.killed),
            departed=sorted(departed - stopped) if realtime else None,
            wall_time_s=self.finished - self.started,
            startup_s=self.startup_s,
            plant_wall_s=self.plant_wall_s,
            steps_done=self.steps_done,
            steps_per_s=scenario.steps / self.plant_wall_s if self.plant_wall_s else None,
            cpu_s=dict(sorted(self.cpu_s.items())),
            peak_rss_mb=dict(sorted(self.rss_mb.items())),
            removed_shm_segments=len(self.removed_segments),
            stalls_s=dict(sorted(self.stalls_s.items())),
            stalls_waited_on=stall_causes(self.waits),
            not_running_s=dict(sorted(self.not_running_s.items())),
            unwritten_logs=sorted(self.log_errors),
            realtime=dict(sorted(self.realtime.items())) if self.realtime else None,
            view=(
                {"url": self.view.url, "exit_code": view_code} if self.view is not None else None
            ),
        )
        if realtime:
            summary = dataclasses.replace(summary, **realtime_summary(scenario, self.plant_wall_s))
        return summary

    def _follow_view(self) -> None:
        """Say where the view serves once it listens (or that it failed: the run goes on
        without it), and let it subscribe once every node is ready."""
        view = self.view
        if view is None or view.process is None:
            return
        if not self._view_announced:
            failed = not view.ready.is_set() and view.process.poll() is not None
            if view.ready.is_set() or failed:
                self._view_announced = True
                if failed:
                    why = [line for line in view.lines if line.startswith("error:")] or [
                        "no error message"
                    ]
                    print(
                        f"warning: the live view did not start ({why[-1]}); the run goes on "
                        f"without it; see {self.options.out}/logs/view.log",
                        file=sys.stderr,
                    )
                elif not self.options.quiet:
                    print(f"live view: {view.url} (Foxglove: Open connection)", file=sys.stderr)
        if not self._view_released and self.startup_s is not None:
            self._view_released = view.release()

    def _on_interrupt(self, signum: int, frame: object) -> None:
        self.interrupted = True

    def tail(self, name: str) -> list[str]:
        """What a failed process said last: its error lines (a container's may be followed
        by many lines of the nodes it hosts), then the last lines of its output."""
        node = next((n for n in self.nodes + self.extras if n.name == name), None)
        if node is None:
            return []
        return node.tail()

    def label(self, name: str) -> str:
        return next((n.label for n in self.nodes if n.name == name), name)
