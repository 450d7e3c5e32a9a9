"""Benchmark: steps/s of the distributed run, for the paper's scenario and larger N.

Prints, for each case, the distributed run's steps/s with and without the recorder, next to
the centralized reference run's steps/s measured in the same invocation (the baseline: the
same math without ROS), so that numbers from noisy machines can be compared as ratios.

    .venv/bin/python benchmarks/runtime.py [--duration 4] [--agents 5 10 20]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent


def ring_scenario(n: int, duration: float) -> dict:
    """N agents on a circle, a ring plus every second chord, leader-only v* (Prop. 2)."""
    angles = 2 * np.pi * np.arange(n) / n
    positions = np.stack([3 * np.cos(angles), 3 * np.sin(angles)], axis=1)
    edges = [[(i + 1) % n + 1, i + 1] for i in range(n)]
    edges += [[(i + 2) % n + 1, i + 1] for i in range(0, n, 2) if n > 4]
    rng = np.random.default_rng(0)
    return {
        "name": f"ring_{n}",
        "dimension": 2,
        "agents": n,
        "graph": {"edges": edges},
        "formation": {"positions": positions.tolist()},
        "initial": {"x": (positions + rng.uniform(-1, 1, size=(n, 2))).tolist()},
        "plant": {"model": "linear", "a": 1, "b": 1},
        "reference_velocity": {"known_to": "leader", "leader": 1, "w0": [1, 1]},
        "controller": {"variant": "plain"},
        "time": {"dt": 0.001, "duration": duration},
    }


def reference_rate(path: Path) -> float:
    from binform_sim.run.reference import run_reference
    from binform_sim.scenario import load_scenario

    s = load_scenario(path)
    started = time.perf_counter()
    run_reference(s)
    return s.steps / (time.perf_counter() - started)


def distributed_rate(path: Path, out: Path, record: bool) -> float | None:
    command = [
        sys.executable,
        "-m",
        "binform_sim.cli",
        "run",
        str(path),
        "--out",
        str(out),
        "--quiet",
        "--overwrite",
    ] + ([] if record else ["--no-record"])
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        print(result.stderr, file=sys.stderr)
        return None
    return json.loads((out / "run.json").read_text())["steps_per_s"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="simulated seconds")
    parser.add_argument(
        "--agents",
        type=int,
        nargs="*",
        default=[10, 20],
        help="ring scenarios to add to the paper's N = 5",
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cases = []
        paper = yaml.safe_load((ROOT / "config/paper/a_leader_only.yaml").read_text())
        paper["time"]["duration"] = args.duration
        for name, doc in [("paper A, N=5", paper)] + [
            (f"ring, N={n}", ring_scenario(n, args.duration)) for n in args.agents
        ]:
            path = Path(tmp) / f"{doc['name']}.yaml"
            path.write_text(yaml.safe_dump(doc))
            cases.append((name, path))
        print(
            f"{'case':<14} {'reference':>10} {'no recorder':>12} {'recorded':>10} "
            f"{'recorded/reference':>19}"
        )
        for name, path in cases:
            ref = reference_rate(path)
            bare = distributed_rate(path, Path(tmp) / "bare", record=False)
            rec = distributed_rate(path, Path(tmp) / "rec", record=True)
            ratio = f"{rec / ref:.3f}" if rec else "-"
            print(
                f"{name:<14} {ref:>10.0f} {bare or float('nan'):>12.0f} "
                f"{rec or float('nan'):>10.0f} {ratio:>19}",
                flush=True,
            )


if __name__ == "__main__":
    main()
