"""The tests' helpers, in one module (conftest.py holds only fixtures and hooks): the
repository's paths and the paper's runs, the binform command line, shortened paper runs,
recorded runs, bags, shared-memory watching, sweeps' tables, an rclpy node of the test's
own. What the benchmarks share with the tests is binform_sim.testing's (re-exported here)."""

from __future__ import annotations

import csv
import dataclasses
import os
import re
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from binform_sim.run.domains import claimed_domain
from binform_sim.testing import (  # noqa: F401 - the tests import them from here
    cli,
    cpu_seconds,
    dask_cluster,
    free_port,
    pid_of,
    processes_of,
    run_pids,
    stat_fields,
    steps_done,
)

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "config" / "paper"
# The columns of sweep.csv that a point's run decides (not its wall time, host or run dir).
SWEEP_RESULTS = ["status", "band", "band_rms", "settling_time", "steps", "messages_per_edge_per_s"]
PAPER_RUNS = [
    "a_leader_only",
    "b_case1_constant_disturbance",
    "c_case2_harmonic_tree",
    "d_sec5_observer",
]


def sweep_rows(out: Path) -> list[dict[str, str]]:
    """The rows of ``out/sweep.csv``."""
    with open(out / "sweep.csv") as f:
        return list(csv.DictReader(f))


def sweep_results(table: list[dict[str, str]]) -> list[list[str]]:
    """Each row's point and SWEEP_RESULTS: what two sweeps of the same grid must share."""
    return [[row["point"], *(row[key] for key in SWEEP_RESULTS)] for row in table]


def binform(
    *args: str, check: bool = True, timeout: float = 600, **kwargs
) -> subprocess.CompletedProcess:
    """Run the binform command line in a child process (inherits the test's environment)."""
    result = subprocess.run(
        [sys.executable, "-m", "binform_sim.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=dict(os.environ),
        **kwargs,
    )
    if check and result.returncode != 0:
        raise AssertionError(
            f"binform {' '.join(args)} exited {result.returncode}:\n"
            f"{result.stdout}\n{result.stderr}"
        )
    return result


def binform_all(*commands: list[str]) -> list[subprocess.CompletedProcess]:
    """Several binform commands at once (each its own process); their results in order."""
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "binform_sim.cli", *args],
            text=True,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=dict(os.environ),
        )
        for args in commands
    ]
    results = []
    try:
        for args, proc in zip(commands, procs):
            out, err = proc.communicate(timeout=120)
            results.append(subprocess.CompletedProcess(args, proc.returncode, out, err))
    finally:
        for proc in procs:  # never leave one behind, whatever failed
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    return results


def shortened(name: str, tmp_path: Path, duration: float) -> Path:
    """config/paper/<name>.yaml with time.duration replaced."""
    import yaml

    doc = yaml.safe_load((PAPER / f"{name}.yaml").read_text())
    doc["time"]["duration"] = duration
    path = tmp_path / f"{name}_{duration:g}s.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def wait_until_stepping(out: Path, run: subprocess.Popen, timeout: float = 90) -> None:
    """Until the plant sim of the run ``run`` writing ``out`` reports its first progress
    (the lockstep loop is running); fails if the run exits or takes longer."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert run.poll() is None, f"the run exited early ({run.returncode})"
        if steps_done(out) is not None:
            return
        time.sleep(0.2)
    raise AssertionError(f"the run did not start stepping within {timeout:g} s")


def assert_prefix_of_reference(bag: Path, scenario_file: Path) -> int:
    """The bag's trajectory equals the reference run's first steps; their number (the
    reference is run only as far as the bag goes)."""
    import numpy as np

    from binform_sim.bag.reader import read_trajectory
    from binform_sim.run.reference import run_reference
    from binform_sim.scenario import load_scenario

    _, traj = read_trajectory(bag)
    steps = traj.x.shape[0]
    assert steps > 0
    scenario = load_scenario(scenario_file)
    shortened = dataclasses.replace(scenario, duration=max(steps - 1, 1) * scenario.dt)
    reference = run_reference(shortened)
    for field in ("x", "u", "v_r", "signs"):
        assert np.max(np.abs(getattr(traj, field) - getattr(reference, field)[:steps])) <= 1e-9
    return steps


def bag_messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Every (log time, bytes) per topic, read with rosbags' reader."""
    from rosbags.rosbag2 import Reader

    out: dict[str, list[tuple[int, bytes]]] = {}
    with Reader(bag) as reader:
        for connection, stamp, data in reader.messages():
            out.setdefault(connection.topic, []).append((stamp, bytes(data)))
    return out


PARTICIPANT_SEGMENT = re.compile(r"(sem\.)?fastrtps_[0-9a-f]{16}(_el)?")  # not the ports


class ShmWatch:
    """The Fast DDS files in /dev/shm that this test's processes (this pytest process and
    every process it started) use, sampled every 0.1 s while it runs, so that what the test
    left behind is told apart from what other tests on the machine hold or leave.
    ``left_behind()`` are its participant segments that still exist and no live process maps
    (the shared port mailboxes are Fast DDS's to reclaim); ``clean()`` removes every stale
    file of the test's, ports included: ``binform shm clean`` for this test only."""

    def __init__(self) -> None:
        from binform_sim.run.shm import SegmentUse

        self._use = SegmentUse(period_s=0.0)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)

    @property
    def seen(self) -> set[str]:
        return self._use.seen

    def _sample(self) -> None:
        while not self._stop.wait(0.1):
            self._use.sample(time.monotonic())

    def __enter__(self) -> ShmWatch:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        self._use.sample(time.monotonic())

    def left_behind(self) -> list[str]:
        from binform_sim.run.shm import stale_segments

        assert self.seen, "no shared-memory segment of the test's processes was seen"
        return [n for n in stale_segments(within=self.seen) if PARTICIPANT_SEGMENT.fullmatch(n)]

    def clean(self) -> list[str]:
        from binform_sim.run.shm import remove_stale_segments

        return remove_stale_segments(within=self.seen)


def bag_counts(bag: Path) -> dict[str, int]:
    """Messages per topic of a closed bag."""
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


class SpinningNode:
    """An ordinary rclpy node of the test (not project code) on the test's ROS domain, in a
    context of its own, spun in a background thread once :meth:`start` is called."""

    def __init__(self, name: str) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.node import Node

        self.context = Context()
        rclpy.init(context=self.context, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
        self.node = Node(
            name, context=self.context, enable_rosout=False, start_parameter_services=False
        )

    def start(self) -> None:
        from rclpy.executors import SingleThreadedExecutor

        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._stop = False
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self._stop:
            self.executor.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self._stop = True
        self.thread.join(timeout=5)
        self.executor.shutdown(timeout_sec=0)
        self.node.destroy_node()
        self.context.try_shutdown()


def background_run(
    scenario: Path,
    out: Path,
    domain: int,
    *options: str,
    stdout: Any = subprocess.PIPE,
    stderr: Any = subprocess.PIPE,
    nice: int = 0,
) -> subprocess.Popen:
    """``binform run`` of ``scenario`` into ``out`` on ``domain``, not waited for. ``nice``:
    the run and its nodes at that niceness, for a run that only has to be alive while a test
    probes it (a lockstep run takes all the CPU it gets; the other tests need it more)."""
    command = cli("run", str(scenario), "--out", str(out), "--domain-id", str(domain), "--quiet")
    return subprocess.Popen(
        [*command, *options],
        stdout=stdout,
        stderr=stderr,
        text=True,
        env=dict(os.environ),
        preexec_fn=(lambda: os.nice(nice)) if nice else None,
    )


@dataclass(frozen=True)
class RecordedRun:
    """A finished ``binform run``: its scenario file, its --out, its exit code and what it
    printed, and the shared-memory segments its processes left behind (support.ShmWatch)."""

    scenario_file: Path
    out: Path
    result: subprocess.CompletedProcess
    left_behind: list[str]


def record_run(scenario_file: Path, out: Path, *options: str) -> RecordedRun:
    """``binform run`` of ``scenario_file`` into ``out`` on a domain of its own, watched;
    fails the test if it does not exit 0."""
    with claimed_domain() as domain, ShmWatch() as shm:
        result = binform(
            "run", str(scenario_file), "--out", str(out), "--domain-id", str(domain),
            "--quiet", *options,
        )  # fmt: skip
    return RecordedRun(scenario_file, out, result, shm.left_behind())
