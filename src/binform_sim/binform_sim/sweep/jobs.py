"""One point of a sweep run by an engine, and its row of results. This runs on a Dask worker
(:mod:`.tasks`); it knows nothing of Dask: ``stopped()`` says when the sweep asks it to stop.

- reference: the centralized ROS-free run (:func:`binform_sim.run.reference.run_reference`)
  in the worker's process; it writes ``scenario.yaml``, ``trajectory.npz`` and
  ``metrics.json`` (what ``binform analyze``, ``compare`` and ``animate`` read back).
- distributed: ``binform run`` as a child process on a ROS domain of its own on the worker's
  host (it claims a free one, :mod:`binform_sim.run.domains`), with its bag, logs, metrics
  and figures.

Either way a point that cannot run (an invalid value, a crash, a killed process) ends as a
row with status ``failed`` and the error text; it never stops the sweep. A stopped point is
a row with status ``interrupted`` (a distributed one has closed its bag). A ``binform run``
child gets SIGTERM if its worker dies (PR_SET_PDEATHSIG), so none outlives it.
"""

from __future__ import annotations

import ctypes
import json
import shutil
import signal
import socket
import subprocess
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import numpy as np
import yaml

from binform_common import files
from binform_common.exit_codes import exit_text
from binform_sim.analysis.metrics import compute_metrics
from binform_sim.run.reference import run_info, run_reference
from binform_sim.run.summary import RunInfo
from binform_sim.scenario import ScenarioError, parse_scenario

PR_SET_PDEATHSIG = 1
STOP_GRACE_S = 30.0  # a distributed point stops its nodes and closes its bag in this time
POLL_S = 0.1  # how often a distributed point's process is looked at
EDGE_SIGN = "/edge_"  # /edge_<k>/sign: the sensor's messages, one per edge
_prctl = ctypes.CDLL(None, use_errno=True).prctl  # looked up before any fork


class Stopped(Exception):
    """The sweep asked a running point to stop."""


def child_setup() -> None:
    """In a ``binform run`` child, before it starts: SIGTERM when the thread that started it
    dies (its worker, however it dies), and SIGINT back to its default, since a local
    cluster's workers ignore it (:mod:`.cluster`) and binform run stops on it."""
    _prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def one_line(text: str) -> str:
    """An error text as one table cell."""
    return "; ".join(line.strip(" -") for line in str(text).splitlines() if line.strip())


def refusal(exc: ScenarioError) -> str:
    """What the scenario reader refuses in a point, without the file name."""
    return "invalid scenario: " + "; ".join(str(p) for p in exc.problems)


def failed(error: str, **extra: Any) -> dict[str, Any]:
    return {"status": "failed", "error": one_line(error), **extra}


def measured(metrics: dict[str, Any], duration: float, steps: int) -> dict[str, Any]:
    """The row's numbers from a run's metrics: the tail band (``formation_error.tail_max`` of
    :func:`~binform_sim.analysis.metrics.compute_metrics`), its rms, the settling time, and
    the communication per edge: sensor samples per second (the real samples of the metrics'
    ``communication``; else the messages in the bag; else one per step), and the messages a
    send-on-change sensor would send for the same signs (each edge's first sign and every
    change after it)."""
    fe = metrics["formation_error"]
    switches = metrics["sign_switches"]["per_edge"]
    samples = metrics.get("communication", {}).get("samples_per_edge")
    topics = metrics.get("bag_topics")
    if samples:  # real samples (a sensing model's hold markers are not sent messages)
        per_edge = float(np.mean(samples))
    elif topics:
        counts = [v["messages"] for t, v in topics.items() if t.startswith(EDGE_SIGN)]
        per_edge = float(np.mean(counts)) if counts else float("nan")
    else:
        per_edge = float(steps + 1)  # the periodic sensor: every edge's sign at every step
    return {
        "status": "ok",
        "band": fe["tail_max"],
        "band_rms": fe["tail_rms"],
        "settling_time": fe["settling_time"],
        "steps": steps,
        "messages_per_edge_per_s": per_edge / duration,
        "on_change_per_edge_per_s": (float(np.mean(switches)) + 1.0) / duration
        if switches
        else None,
    }


def run_reference_point(
    doc: Any, run_dir: Path, tolerance: float, stopped: Callable[[], bool] = lambda: False
) -> dict[str, Any]:
    """The reference run of one point's document into ``run_dir``; its row's numbers.
    Raises ScenarioError for a document the reader refuses, Stopped once ``stopped()``."""
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "scenario.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    scenario = parse_scenario(doc, str(run_dir / "scenario.yaml"))

    def progress(k: int, steps: int) -> None:
        if k < steps and stopped():
            raise Stopped

    started = time.perf_counter()
    trajectory = run_reference(scenario, progress)
    wall = time.perf_counter() - started
    trajectory.save(run_dir / "trajectory.npz")
    metrics = compute_metrics(trajectory, tolerance=tolerance)
    metrics["source"] = "reference"
    info = run_info(scenario, wall)
    metrics["run"] = info.to_json()
    files.write_text(run_dir / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    row = measured(metrics, scenario.duration, scenario.steps)
    row["steps_per_s"] = info.steps_per_s
    return row


class DistributedJob:
    """A point as ``binform run`` in a child process (its own session: a terminal's Ctrl-C
    reaches the sweep, which stops it through :meth:`stop`), logging to
    ``run_dir/sweep.log``."""

    def __init__(self, scenario_file: Path, run_dir: Path, options: list[str]) -> None:
        run_dir.mkdir(parents=True, exist_ok=True)
        self.run_dir = run_dir
        self._log_path = run_dir / "sweep.log"
        self._log: IO[str] = open(self._log_path, "w")  # noqa: SIM115 - closed in poll/stop
        command = [sys.executable, "-m", "binform_sim.cli", "run", str(scenario_file)]
        command += ["--out", str(run_dir), "--quiet", *options]
        self._process = subprocess.Popen(
            command,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
            preexec_fn=child_setup,
        )

    def _error(self, code: int | None) -> str:
        lines = self._log_path.read_text(errors="replace").splitlines()
        start = next((n for n, line in enumerate(lines) if line.startswith("error")), None)
        shown = lines[start : start + 6] if start is not None else lines[-3:]
        return f"binform run {exit_text(code)}: " + one_line("\n".join(shown))

    def poll(self) -> dict[str, Any] | None:
        code = self._process.poll()
        if code is None:
            return None
        self._log.close()
        if code != 0:
            return failed(self._error(code))
        try:
            metrics = json.loads((self.run_dir / "metrics.json").read_text())
        except (OSError, json.JSONDecodeError) as exc:
            return failed(f"binform run wrote no readable metrics.json: {exc}")
        try:
            info = RunInfo.from_json(metrics.get("run") or {})
        except (ValueError, TypeError) as exc:
            return failed(f"binform run wrote a metrics.json without its run: {exc}")
        row = measured(metrics, float(info.duration), int(info.steps))
        row["steps_per_s"] = info.steps_per_s
        return row

    def stop(self) -> None:
        """SIGINT (binform run stops its nodes and closes the bag), then SIGKILL."""
        if self._process.poll() is None:
            self._process.send_signal(signal.SIGINT)
            try:
                self._process.wait(STOP_GRACE_S)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
        self._log.close()


def crashed(exc: Exception, run_dir: Path) -> dict[str, Any]:
    """The row of a point that crashed: its traceback in ``run_dir``/error.txt; a point
    the disk refused (full) is failed with that line, and its files removed."""
    if files.is_disk_error(exc):
        shutil.rmtree(run_dir, ignore_errors=True)
        assert isinstance(exc, OSError)
        return failed(files.cannot_write(exc, run_dir).removeprefix("error: "))
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "error.txt").write_text(traceback.format_exc())
    return failed(f"{type(exc).__name__}: {exc} (traceback in {run_dir}/error.txt)")


def interrupted() -> dict[str, Any]:
    return {"status": "interrupted", "error": "stopped by Ctrl-C"}


def _distributed_point(
    doc: Any, scenario_file: Path, run_dir: Path, options: list[str], stopped: Callable[[], bool]
) -> dict[str, Any]:
    try:  # refused values fail here, as in the reference engine, with nothing started
        parse_scenario(doc, str(scenario_file))
    except ScenarioError as exc:
        return failed(refusal(exc))
    # the client wrote it too; written again for a worker that does not share its filesystem
    scenario_file.parent.mkdir(parents=True, exist_ok=True)
    scenario_file.write_text(yaml.safe_dump(doc, sort_keys=False))
    job = DistributedJob(scenario_file, run_dir, options)
    while (row := job.poll()) is None:
        if stopped():
            job.stop()
            return interrupted()
        time.sleep(POLL_S)
    return row


def run_point(
    engine: str,
    doc: Any,
    out: Path,
    name: str,
    tolerance: float,
    options: list[str],
    stopped: Callable[[], bool],
) -> dict[str, Any]:
    """Point ``name`` of the sweep in ``out`` by ``engine``: its run in ``out/runs/name``
    (an earlier try's files there go first), a distributed point's scenario file in
    ``out/scenarios/name.yaml``; the row, with the host it ran on and its wall time."""
    run_dir = out / "runs" / name
    shutil.rmtree(run_dir, ignore_errors=True)
    began = time.monotonic()
    if engine == "reference":
        try:
            row = run_reference_point(doc, run_dir, tolerance, stopped)
        except Stopped:
            row = interrupted()
        except ScenarioError as exc:
            row = failed(refusal(exc))
        except Exception as exc:  # a crashed point is a row, not the end of the sweep
            row = crashed(exc, run_dir)
    else:
        scenario_file = out / "scenarios" / f"{name}.yaml"
        row = _distributed_point(doc, scenario_file, run_dir, options, stopped)
    row["wall_s"] = time.monotonic() - began
    row["host"] = socket.gethostname()
    return row
