"""A run directory read back for analysis: from its bag alone, or from a reference run's files.

``DIR/bag`` (``binform run``) is read with :mod:`binform_sim.bag.reader`; otherwise
``DIR/trajectory.npz`` + ``DIR/scenario.yaml`` (``binform reference``).
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from binform_sim.run.summary import RunInfo
from binform_sim.scenario import Scenario, ScenarioError, load_scenario
from binform_sim.trajectory import Trajectory


class AnalysisError(RuntimeError):
    """The directory holds no analysable run; the message says what is missing."""


@dataclass
class LoadedRun:
    """A run read back from its directory."""

    run_dir: Path
    source: str  # "bag" | "reference"
    scenario: Scenario
    trajectory: Trajectory
    topics: dict[str, dict[str, Any]] | None  # bag runs: topic -> type, messages, bytes
    run_info: RunInfo | None  # DIR/run.json, or an earlier metrics.json's run
    realtime: dict[str, dict[str, float]] | None = None  # realtime bags: last diagnostics


def _run_info(run_dir: Path) -> RunInfo | None:
    """DIR/run.json (``binform run``), else the "run" block of an earlier DIR/metrics.json;
    None (and a warning for a file that is there) if neither holds one."""
    for name, key in (("run.json", None), ("metrics.json", "run")):
        path = run_dir / name
        if not path.is_file():
            continue
        try:
            data = json.loads(path.read_text())
            info = data if key is None else data.get(key)
            if isinstance(info, dict):
                return RunInfo.from_json(info)
        except (ValueError, TypeError, AttributeError) as exc:
            print(f"warning: {path} holds no run record ({exc}): left out", file=sys.stderr)
    return None


def load_run(run_dir: Path) -> LoadedRun:
    """Scenario and trajectory of a run directory: from DIR/bag if there is one (the bag
    alone), else from DIR/trajectory.npz and DIR/scenario.yaml."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise AnalysisError(f"{run_dir} is not a directory")
    bag = run_dir / "bag"
    if bag.exists():
        # rosbags only for bag runs: reference runs analyse without it.
        from binform_sim.bag.reader import (  # noqa: PLC0415
            BagError,
            read_run,
            realtime_diagnostics,
            topic_stats,
            trajectory_from_raw,
        )

        try:
            raw, namespace = read_run(bag)  # in the run's names, whatever its namespace
            scenario, traj = trajectory_from_raw(raw, bag)
        except (BagError, ScenarioError) as exc:
            raise AnalysisError(str(exc)) from exc
        stats, info = topic_stats(raw, bag, namespace), _run_info(run_dir)
        diagnostics = realtime_diagnostics(raw) or None
        return LoadedRun(run_dir, "bag", scenario, traj, stats, info, diagnostics)
    npz, yaml_path = run_dir / "trajectory.npz", run_dir / "scenario.yaml"
    if not npz.is_file():
        raise AnalysisError(
            f"{run_dir} has neither bag/ (a `binform run` recording) nor "
            f"trajectory.npz (a `binform reference` run)"
        )
    if not yaml_path.is_file():
        raise AnalysisError(
            f"{run_dir} has trajectory.npz but no scenario.yaml: copy the "
            f"scenario file that made it to {yaml_path}"
        )
    try:
        scenario = load_scenario(yaml_path)
    except ScenarioError as exc:
        raise AnalysisError(str(exc)) from exc
    return LoadedRun(run_dir, "reference", scenario, Trajectory.load(npz), None, _run_info(run_dir))
