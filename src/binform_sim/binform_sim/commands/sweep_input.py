"""What can refuse a sweep before it starts, checked before anything is written: its grid
(``--set`` axes, ``--seeds``), its ``--out``, and the Dask cluster it runs on."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

from binform_sim.run.outdir import clear, out_problem
from binform_sim.scenario import ScenarioError, parse_scenario
from binform_sim.scenario.fields import parse_axis, path_text
from binform_sim.scenario.overrides import axis_problems
from binform_sim.sweep import state
from binform_sim.sweep.cluster import Cluster, ClusterError, connect
from binform_sim.sweep.grid import Point, SweepInputError, grid_points, parse_axes
from binform_sim.sweep.table import SEED_PATH

SWEEP_FILES = ("sweep.csv", "sweep.md", state.STATE_FILE, "communication.png", "runs", "scenarios")
MAX_SEEDS = 1000


def cores() -> int:
    return len(os.sched_getaffinity(0))


def distributed_jobs() -> int:
    """A per-node run of the paper's five agents keeps about 2 cores busy
    (docs/performance.md), but its start-up and analysis leave them idle: on 2 cores two points
    at once took 0.78x the wall time of one at a time (benchmarks/sweep_jobs.py). So 2, or one per
    2 cores beyond 4."""
    return max(2, cores() // 2)


def sweep_out_problem(out: Path, overwrite: bool) -> str | None:
    """Why ``out`` cannot take this sweep (checked before anything is written)."""
    held = sorted(n for n in SWEEP_FILES if (out / n).exists())
    held += sorted(p.name for p in out.glob("band_vs_*.png"))
    return out_problem(out, held, "sweep", overwrite)


def clear_earlier(out: Path) -> None:
    """--overwrite: an earlier sweep's files, nothing else."""
    clear(out, [*(out / name for name in SWEEP_FILES), *out.glob("band_vs_*.png")])


def _has_random_sensing(doc: Any) -> bool:
    try:
        sensing = parse_scenario(doc, "").sensing
    except ScenarioError:
        return False
    return sensing is not None and any(model.random for model in sensing.edges)


def seed_option(base: Any, seeds: int, points: list[Point]) -> str:
    """``sensing.seed=S,S+1,...``: K seeds from the scenario's own (``sensing.seed``, 0 if
    it gives none); SweepInputError if K is out of range or no point has a random sensing
    law (every seed would give the same run)."""
    if not 2 <= seeds <= MAX_SEEDS:
        raise SweepInputError(
            f"--seeds {seeds}: give from 2 to {MAX_SEEDS} seeds (2 at least for an interval)"
        )
    if not any(p.doc is not None and _has_random_sensing(p.doc) for p in points):
        raise SweepInputError(
            f"--seeds {seeds}: no point of this sweep has a random sensing law (noise, "
            "dropout, a random band or a random delay), so every seed gives the same run; "
            "add one to the scenario's sensing: section or sweep one with --set"
        )
    sensing = base.get("sensing") if isinstance(base, dict) else None
    first = sensing.get("seed", 0) if isinstance(sensing, dict) else 0
    first = first if type(first) is int and first >= 0 else 0
    return f"{SEED_PATH}=" + ",".join(str(first + n) for n in range(seeds))


def grid(args: argparse.Namespace, base: Any) -> tuple[list[Any], list[Point]]:
    """The axes and the points of the grid (SweepInputError naming every fault)."""
    options = list(args.set or [])
    axes = parse_axes(options)
    if args.seeds is not None:
        if any(path_text(a.tokens) == SEED_PATH for a in axes):
            raise SweepInputError(
                f"--seeds and --set {SEED_PATH}=... both give the seeds; give one of them"
            )
        axes.append(parse_axis(seed_option(base, args.seeds, grid_points(base, axes))))
    problems = [str(p) for p in axis_problems(base, axes, args.scenario)]
    if problems:
        raise SweepInputError("\n".join(problems))
    return axes, grid_points(base, axes)


def cluster_of(args: argparse.Namespace) -> Cluster:
    """The cluster the points run on; ClusterError naming the fault."""
    default = cores() if args.engine == "reference" else distributed_jobs()
    cluster = connect(args.scheduler, args.jobs or default)
    if cluster.threads == 0:
        cluster.close()
        raise ClusterError(
            f"--scheduler {args.scheduler}: the scheduler has no workers; start some with "
            f"`dask worker {args.scheduler}`"
        )
    return cluster
