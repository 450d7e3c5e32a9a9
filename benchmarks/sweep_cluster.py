"""The cost of running a sweep's points on Dask: one reference sweep of paper run A (24 points
by default: dt x duration), timed whole (`binform sweep`, as a user runs it) on the local Dask
cluster and on a cluster of a `dask scheduler` with two `dask worker`s started here on
127.0.0.1; with --old-src, also by an older binform tree (e.g. the home-made scheduler of
14b9706: `git archive 14b9706 src | tar -x -C /tmp/old`), in the same invocation, A B C A B C.

    .venv/bin/python benchmarks/sweep_cluster.py --repeat 3 --old-src /tmp/old/src

Prints each wall time, the median per way, and the overhead per point against the first way
((median - first's median) / points, and as a share of the first's time per point).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

from binform_sim.testing import cli, dask_cluster

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "config" / "paper" / "a_leader_only.yaml"
PACKAGES = ("binform_common", "binform_agent", "binform_sensor", "binform_sim")
QUIET_WORKER = {  # what docs/tutorials/sweep.md tells cluster users to give their workers
    **os.environ,
    "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1",
    "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False",
    "DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL": "1s",
    "DASK_DISTRIBUTED__ADMIN__SYSTEM_MONITOR__INTERVAL": "5s",
}


def sweep(out: Path, grid: list[str], extra: list[str], env: dict[str, str]) -> float:
    """Wall seconds of one `binform sweep` (RuntimeError if a point did not end ok)."""
    command = cli("sweep", str(SCENARIO), *grid)
    command += ["--out", str(out), "--overwrite", *extra]
    started = time.monotonic()
    result = subprocess.run(command, capture_output=True, text=True, check=False, env=env)
    wall = time.monotonic() - started
    if result.returncode != 0 or "failed" in result.stdout or "interrupted" in result.stdout:
        raise RuntimeError(f"binform sweep: {result.stdout[-2000:]}\n{result.stderr[-2000:]}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="rounds (default 3)")
    parser.add_argument("--dt", default="0.004,0.002,0.001", help="dt values (default 3)")
    parser.add_argument(
        "--durations", default="8,12,16,20,24,28,32,36", help="T values in s (default 8)"
    )
    parser.add_argument("--old-src", type=Path, default=None, help="an older tree's src/")
    args = parser.parse_args()
    grid = ["--set", f"time.dt={args.dt}", "--set", f"time.duration={args.durations}"]
    points = len(args.dt.split(",")) * len(args.durations.split(","))
    print(f"{len(os.sched_getaffinity(0))} cores, load {os.getloadavg()[0]:.2f}; {points} points")
    with (
        tempfile.TemporaryDirectory() as tmp,
        dask_cluster(Path(tmp), ("w1", "w2"), env=QUIET_WORKER) as (address, _),
    ):
        env = dict(os.environ)
        ways: dict[str, tuple[list[str], dict[str, str]]] = {}
        if args.old_src is not None:
            old_path = os.pathsep.join(str(args.old_src / p) for p in PACKAGES)
            ways["old tree"] = ([], {**env, "PYTHONPATH": old_path})
        ways["local Dask"] = ([], env)
        ways["2-worker cluster"] = (["--scheduler", address], env)
        walls: dict[str, list[float]] = {name: [] for name in ways}
        for _ in range(args.repeat):
            for name, (extra, way_env) in ways.items():
                wall = sweep(Path(tmp) / "out", grid, extra, way_env)
                walls[name].append(wall)
                print(f"{name:>17}: {wall:6.2f} s", flush=True)
    first = next(iter(walls))
    base = statistics.median(walls[first])
    print(f"load {os.getloadavg()[0]:.2f}")
    for name, values in walls.items():
        median = statistics.median(values)
        extra = (median - base) / points
        print(
            f"{name:>17}: median {median:6.2f} s (range {min(values):.2f}-{max(values):.2f}); "
            f"per point {extra * 1000:+.0f} ms against {first} "
            f"({100 * extra / (base / points):+.1f} % of its time per point)"
        )


if __name__ == "__main__":
    main()
