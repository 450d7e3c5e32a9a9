"""How many points of a sweep to run at once: one `binform sweep` per engine and --jobs value,
the same grid each time, its wall time and its seconds per point printed (one line each).

    .venv/bin/python benchmarks/sweep_jobs.py --points 4 --duration 5
"""

from __future__ import annotations

import argparse
import os
import subprocess
import tempfile
import time
from pathlib import Path

from binform_sim.testing import cli

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "config" / "paper" / "a_leader_only.yaml"


def sweep(out: Path, engine: str, jobs: int, dts: list[float], duration: float) -> float:
    """Wall seconds of one `binform sweep` (RuntimeError if it fails)."""
    command = cli("sweep", str(SCENARIO))
    command += ["--set", "time.dt=" + ",".join(f"{v:g}" for v in dts)]
    command += ["--set", f"time.duration={duration:g}", "--out", str(out)]
    command += ["--engine", engine, "--jobs", str(jobs)]
    started = time.monotonic()
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    wall = time.monotonic() - started
    if result.returncode != 0 or "failed" in result.stdout:
        raise RuntimeError(f"binform sweep: {result.stdout}\n{result.stderr[-2000:]}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=4, help="grid points (default 4)")
    parser.add_argument("--duration", type=float, default=5.0, help="T in s (default 5)")
    parser.add_argument(
        "--engines", nargs="+", default=["reference", "distributed"], help="engines to time"
    )
    parser.add_argument("--jobs", nargs="+", type=int, default=[1, 2], help="--jobs values")
    args = parser.parse_args()
    dts = [0.01 / 2**k for k in range(args.points)]
    dts = [round(v, 9) for v in dts]
    print(f"{len(os.sched_getaffinity(0))} cores; run A, T = {args.duration:g} s, dt = {dts}")
    with tempfile.TemporaryDirectory() as tmp:
        for engine in args.engines:
            for jobs in args.jobs:
                out = Path(tmp) / f"{engine}_{jobs}"
                wall = sweep(out, engine, jobs, dts, args.duration)
                print(
                    f"{engine:>11} --jobs {jobs}: {wall:6.1f} s for {len(dts)} points "
                    f"({wall / len(dts):.1f} s per point)",
                    flush=True,
                )


if __name__ == "__main__":
    main()
