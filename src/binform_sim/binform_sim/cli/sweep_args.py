"""The arguments of binform sweep and binform animate."""

from __future__ import annotations

import argparse

from binform_sim.cli.common import Subparsers, add_command


def add_sweep(sub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    p = add_command(
        sub,
        "sweep",
        "one scenario over a grid of field values, run in parallel: sweep.csv, sweep.md "
        "(table and fitted log-log slopes of the tail band) and plots",
        "binform sweep config/paper/a_leader_only.yaml --set time.dt=0.004,0.002,0.001 "
        "--out runs/dt\n"
        "         binform sweep S.yaml --set time.dt=0.002,0.001 --set time.duration=10,20 "
        "--out runs/grid\n"
        "         binform sweep S.yaml --set time.dt=0.002,0.001 --engine distributed "
        "--out runs/dt_dist\n"
        "         binform sweep config/sensing/noise.yaml --set time.dt=0.004,0.002 --seeds 5 "
        "--out runs/mc --scheduler tcp://HOST:8786",
        [par["tolerance"]],
    )
    p.add_argument("scenario", help="scenario YAML file (the base of every point)")
    p.add_argument(
        "--set",
        action="append",
        required=True,
        metavar="PATH=V1,V2,...",
        help="a field of the scenario and its values: a dotted path (list indices as [i] "
        "or .i, e.g. initial.x[2][0]), values as YAML (0.002, '[1, 1]'); repeat for a grid "
        "over several fields",
    )
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument(
        "--engine",
        choices=["reference", "distributed"],
        default="reference",
        help="reference (default: the centralized ROS-free run, one process per point) or "
        "distributed (binform run per point, each on a free ROS domain)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="points run at once (default: the core count for reference; for distributed "
        "2, or one per 2 cores beyond 4; with --scheduler, the cluster's worker threads); "
        "a local cluster gets this many workers",
    )
    p.add_argument(
        "--placement",
        default="auto",
        help="distributed engine: binform run --placement of every point (default auto)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the points on the Dask cluster of this scheduler (tcp://HOST:PORT; workers "
        "started with `dask worker ADDRESS`) instead of a local cluster sized to this machine",
    )
    p.add_argument(
        "--seeds",
        type=int,
        default=None,
        metavar="K",
        help="repeat every point with K seeds of its random sensing models (sensing.seed = "
        "the scenario's seed and the K - 1 after it): sweep.md gives the mean band and its "
        "95 %% interval per point, the slopes fit every seed",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="run only the points of the sweep in --out that have no ok row (the same "
        "scenario, --set, --seeds and options; a different grid is refused)",
    )
    p.add_argument("--overwrite", action="store_true", help="replace an earlier sweep in --out")


def add_animate(sub: Subparsers, par: dict[str, argparse.ArgumentParser]) -> None:
    """binform animate."""
    p = add_command(
        sub,
        "animate",
        "an animation of a run: the agents, their edges coloured by the current sign, "
        "the desired shape as a ghost (MP4 with ffmpeg, else GIF)",
        "binform animate runs/a --frames 300 --fps 25",
    )
    p.add_argument(
        "dir",
        help="run directory: DIR/bag (binform run) or DIR/trajectory.npz + "
        "DIR/scenario.yaml (binform reference, a sweep point)",
    )
    p.add_argument(
        "--out",
        default=None,
        help="file to write, .mp4 or .gif (default DIR/animation.mp4 if ffmpeg is "
        "present, else DIR/animation.gif)",
    )
    p.add_argument(
        "--frames", type=int, default=200, help="frames, evenly spaced in time (default 200)"
    )
    p.add_argument("--fps", type=int, default=20, help="frames per second (default 20)")
