"""Benchmark: the sensing models on paper run A, as the centralized reference run computes them.

For config/paper/a_leader_only.yaml (no sensing: section) and every config/sensing/*.yaml,
shortened to ``--duration`` seconds, runs the reference run (which applies exactly the laws
the coarse sensor node applies, binform_sensor.models) and prints the formation error in the
tail, the sign switches, the communication cost (real samples delivered per edge per second,
binform_sim.analysis.metrics.messages_per_second) and the reference run's steps/s (the cost
of the models' per-edge Python steps). ``--json FILE`` writes the rows.

    .venv/bin/python benchmarks/sensing.py [--duration 10] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import yaml

from binform_sim.analysis.metrics import compute_metrics, messages_per_second
from binform_sim.run.reference import run_reference
from binform_sim.scenario import parse_scenario

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    files = [ROOT / "config" / "paper" / "a_leader_only.yaml"]
    files += sorted((ROOT / "config" / "sensing").glob("*.yaml"))
    rows = []
    header = "| model | tail max \\|z~\\| (m) | tail rms | switches/s per edge (tail) | "
    header += "samples/s per edge (mean, min-max) | reference steps/s |"
    print(header)
    print("| --- | --- | --- | --- | --- | --- |")
    for path in files:
        doc = yaml.safe_load(path.read_text())
        doc["time"]["duration"] = args.duration
        s = parse_scenario(doc, str(path))
        started = time.perf_counter()
        traj = run_reference(s)
        elapsed = time.perf_counter() - started
        m = compute_metrics(traj)
        rate = messages_per_second(traj)
        row = {
            "model": "none" if s.sensing is None else path.stem,
            "file": str(path.relative_to(ROOT)),
            "tail_max": m["formation_error"]["tail_max"],
            "tail_rms": m["formation_error"]["tail_rms"],
            "switches_per_s": float(np.mean(m["sign_switches"]["tail_per_edge_per_second"])),
            "samples_per_s": [float(v) for v in rate],
            "steps_per_s": s.steps / elapsed,
        }
        rows.append(row)
        print(
            f"| {row['model']} | {row['tail_max']:.4f} | {row['tail_rms']:.4f} | "
            f"{row['switches_per_s']:.0f} | {rate.mean():.0f} ({rate.min():.0f}-{rate.max():.0f})"
            f" | {row['steps_per_s']:.0f} |",
            flush=True,
        )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
