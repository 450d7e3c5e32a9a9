"""One point of a sweep run by an engine, in a process of its own, and its row of results.

- reference: the centralized ROS-free run (:func:`binform_sim.run.reference.run_reference`)
  in a forked child process; it writes ``scenario.yaml``, ``trajectory.npz`` and
  ``metrics.json`` (what ``binform analyze``, ``compare`` and ``animate`` read back).
- distributed: ``binform run`` as a child process on a ROS domain of its own (it claims a
  free one, :mod:`binform_sim.run.domains`), with its bag, logs, metrics and figures.

Either way a point that cannot run (an invalid value, a crash, a killed process) ends as a
row with status ``failed`` and the error text; it never stops the sweep. Each child gets
SIGTERM if the sweep dies (PR_SET_PDEATHSIG), so none outlives it.
"""

from __future__ import annotations

import ctypes
import json
import multiprocessing
import signal
import subprocess
import sys
import time
import traceback
from multiprocessing.connection import Connection
from pathlib import Path
from typing import IO, Any, Protocol

import numpy as np
import yaml

from binform_common.exit_codes import exit_text
from binform_sim.analysis.metrics import compute_metrics
from binform_sim.run.reference import run_reference
from binform_sim.scenario import ScenarioError, parse_scenario
from binform_sim.sweep.grid import Point

PR_SET_PDEATHSIG = 1
STOP_GRACE_S = 30.0  # a distributed point stops its nodes and closes its bag in this time
EDGE_SIGN = "/edge_"  # /edge_<k>/sign: the sensor's messages, one per edge


def die_with_parent() -> None:
    """In a child: get SIGTERM when the sweep dies, however it dies."""
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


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


def run_reference_point(doc: Any, run_dir: Path, tolerance: float) -> dict[str, Any]:
    """The reference run of one point's document into ``run_dir``; its row's numbers.
    Raises ScenarioError for a document the reader refuses."""
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "scenario.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
    scenario = parse_scenario(doc, str(run_dir / "scenario.yaml"))
    started = time.perf_counter()
    trajectory = run_reference(scenario)
    wall = time.perf_counter() - started
    trajectory.save(run_dir / "trajectory.npz")
    metrics = compute_metrics(trajectory, tolerance=tolerance)
    metrics["source"] = "reference"
    metrics["run"] = {
        "kind": "reference",
        "scenario": scenario.name,
        "dt": scenario.dt,
        "duration": scenario.duration,
        "steps": scenario.steps,
        "wall_time_s": wall,
        "steps_per_s": scenario.steps / wall if wall else None,
    }
    (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    row = measured(metrics, scenario.duration, scenario.steps)
    row["steps_per_s"] = metrics["run"]["steps_per_s"]
    return row


def _reference_child(doc: Any, run_dir: Path, tolerance: float, send: Connection) -> None:
    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the sweep stops its children itself
    try:
        result = run_reference_point(doc, run_dir, tolerance)
    except ScenarioError as exc:
        result = failed(refusal(exc))
    except Exception as exc:  # a crashed point is a row, not the end of the sweep
        (run_dir / "error.txt").write_text(traceback.format_exc())
        result = failed(f"{type(exc).__name__}: {exc} (traceback in {run_dir}/error.txt)")
    send.send(result)
    send.close()


class Job(Protocol):
    """A point being run: ``poll`` returns its row once it has ended, ``stop`` ends it."""

    def poll(self) -> dict[str, Any] | None: ...

    def stop(self) -> None: ...


class ReferenceJob:
    """A point's reference run in a forked child process."""

    def __init__(self, point: Point, run_dir: Path, tolerance: float) -> None:
        context = multiprocessing.get_context("fork")
        self._receive, send = context.Pipe(duplex=False)
        self._process = context.Process(
            target=_reference_child, args=(point.doc, run_dir, tolerance, send), daemon=True
        )
        self._process.start()
        send.close()

    @property
    def pid(self) -> int | None:
        return self._process.pid

    def poll(self) -> dict[str, Any] | None:
        if self._receive.poll() or not self._process.is_alive():
            try:
                result: dict[str, Any] = self._receive.recv()
            except EOFError:  # ended without a word: killed, or crashed in C
                self._process.join()
                result = failed(
                    f"the point's process ended without a result "
                    f"({exit_text(self._process.exitcode)})"
                )
            self._process.join()
            self._receive.close()
            return result
        return None

    def stop(self) -> None:
        if self._process.is_alive():
            self._process.terminate()
        self._process.join()
        self._receive.close()


class DistributedJob:
    """A point as ``binform run`` in a child process (its own session: a terminal's Ctrl-C
    reaches the sweep, which stops it), logging to ``run_dir/sweep.log``."""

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
            preexec_fn=die_with_parent,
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
        info = metrics.get("run") or {}
        row = measured(metrics, float(info["duration"]), int(info["steps"]))
        row["steps_per_s"] = info.get("steps_per_s")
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
