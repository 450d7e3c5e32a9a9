"""What tests and benchmarks of binform runs share (and a user's own may use): the
``binform`` command line, a run of it and its run.json, the reference run's rate, the live
processes of a run found by its ``--out``, a process's CPU time, a free port, and a Dask
scheduler with workers started as separate processes, the way a cluster's hosts start them.
ROS-free: everything is read from /proc."""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

from binform_common.reports import parse_report
from binform_sim.run.reference import run_reference
from binform_sim.run.summary import RunSummary, read_summary
from binform_sim.scenario import load_scenario


def cli(*args: str) -> list[str]:
    """The command line of ``binform ARGS...`` with this Python."""
    return [sys.executable, "-m", "binform_sim.cli", *args]


def binform_run(scenario: Path, out: Path, *options: str) -> RunSummary:
    """`binform run SCENARIO --out OUT --quiet --overwrite OPTIONS`, the way a user runs it;
    its DIR/run.json, or RuntimeError with the end of its output."""
    command = cli("run", str(scenario), "--out", str(out), "--quiet", "--overwrite", *options)
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        raise RuntimeError(f"binform run exited {result.returncode}:\n{result.stderr[-2000:]}")
    return read_summary(out)


def reference_rate(scenario: Path) -> float:
    """Steps/s of the centralized reference run of ``scenario`` (in this process)."""
    s = load_scenario(scenario)
    started = time.perf_counter()
    run_reference(s)
    return s.steps / (time.perf_counter() - started)


def _command_lines() -> Iterator[tuple[int, list[bytes]]]:
    """(pid, argv) of every live process that could be read."""
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            yield int(pid), Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        except OSError:
            continue


def _mentioning(out: Path) -> Iterator[tuple[int, list[bytes], bytes]]:
    """(pid, argv, command line) of every live process whose command line mentions ``out``
    (a run's launcher and nodes)."""
    mentions = str(out).encode()
    for pid, argv in _command_lines():
        line = b" ".join(argv)
        if mentions in line:
            yield pid, argv, line


def run_pids(out: Path) -> list[int]:
    """Live processes whose command line mentions ``out`` (a run's launcher and nodes)."""
    return [pid for pid, _, _ in _mentioning(out)]


def processes_of(out: Path) -> list[str]:
    """Command lines of the live processes that mention ``out``."""
    return [line.decode(errors="replace") for _, _, line in _mentioning(out)]


def pid_of(out: Path, node: str) -> int:
    """The process hosting ``node`` in the run in ``out``: its own, or a container."""
    for pid, argv, line in _mentioning(out):
        if f"__node:={node}".encode() in argv or f"params/{node}.yaml".encode() in line:
            return pid
    raise LookupError(f"no process hosts {node} of the run in {out}")


def steps_done(out: Path) -> int | None:
    """The samples the plant sim of the run in ``out`` last reported done (its ``progress``
    reports, in plant_sim.log or in the log of the container that hosts it), None before
    the first."""
    for log in sorted((out / "logs").glob("*.log")):
        reports = map(parse_report, log.read_text(errors="replace").splitlines())
        done = [r["done"] for r in reports if r is not None and r["kind"] == "progress"]
        if done:
            return int(done[-1])
    return None


def stat_fields(pid: int) -> list[str]:
    """The fields of /proc/PID/stat after the command name: state, ppid, pgrp, session, ...
    (OSError if the process is gone)."""
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a live process."""
    fields = stat_fields(pid)
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


DASK_SCHEDULER = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
DASK_WORKER = [sys.executable, "-m", "distributed.cli.dask_worker"]


@contextlib.contextmanager
def dask_cluster(
    logs: Path,
    workers: Sequence[str] = ("w1", "w2"),
    nanny: bool = True,
    env: dict[str, str] | None = None,
) -> Iterator[tuple[str, dict[str, subprocess.Popen[bytes]]]]:
    """A ``dask scheduler`` and one single-threaded ``dask worker`` per name in ``workers``,
    each its own process on 127.0.0.1 with its log in ``logs``, no dashboards; yields the
    scheduler's address and the processes by name ("scheduler", then the workers) once
    every worker has joined; all stopped at the end. ``nanny=False``: a killed worker stays
    dead (no nanny starts it again)."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    commands = {"scheduler": [*DASK_SCHEDULER, "--host", "127.0.0.1", "--port", str(port)]}
    for name in workers:
        commands[name] = [*DASK_WORKER, address, "--nthreads", "1", "--name", name]
        commands[name] += ["--host", "127.0.0.1"] + ([] if nanny else ["--no-nanny"])
    started: dict[str, subprocess.Popen[bytes]] = {}
    try:
        for name, command in commands.items():
            with open(logs / f"{name}.log", "w") as log:
                started[name] = subprocess.Popen(
                    [*command, "--no-dashboard"], stdout=log, stderr=subprocess.STDOUT, env=env
                )
        from distributed import Client  # noqa: PLC0415 - Dask only for those who ask

        with Client(address, timeout=30) as client:
            client.wait_for_workers(len(workers), timeout=60)
        yield address, started
    finally:
        # The workers first, then the scheduler: a worker closing while the scheduler closes
        # too had its close cancelled and hung until killed (20 s, seen in the suite).
        worker_processes = [p for name, p in started.items() if name != "scheduler"]
        scheduler_process = [p for name, p in started.items() if name == "scheduler"]
        for group in (worker_processes, scheduler_process):
            for process in group:
                process.terminate()
            for process in group:
                try:
                    process.wait(20)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
