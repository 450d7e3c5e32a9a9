"""Benchmark: speed and scale of the distributed run, every placement, in one invocation.

For N = 5 (the paper's run A), 20, 50, 100 and 200 agents (generated: random graph, p = 3,
leader-only, seed 1) it measures the reference run and `binform run` in each placement
(per-node up to 10 agents, as auto places them; one container with in-process delivery,
and the same over DDS with --no-in-process up to 100; 2 containers up to 50), recorded and not, and,
where every message crosses DDS, the no-math floor of the same placement
(benchmarks/transport_floor.py): steps/s, the ratio to the reference run of the same
invocation and to the floor, CPU ms per step (every process, start-up included), peak RSS
per process, start-up time, messages per second. Prints a table and, with --json, writes
every figure.

    .venv/bin/python benchmarks/scale.py [--agents 5 20 50 100 200] [--json scale.json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

from binform_sim.testing import (
    binform_run,
    cli,
    reference_rate,
)

ROOT = Path(__file__).resolve().parent.parent

DURATION = {5: 3.0, 10: 2.0, 20: 1.5, 50: 1.0, 100: 0.5, 200: 0.3}  # simulated s per case
DDS_MAX_AGENTS = 100  # N = 200 over DDS: the floor was still starting after 4 minutes
# (label, options of binform run, whether every message crosses DDS: then a floor applies)
PLACEMENTS = {
    "per-node": (["--placement", "per-node"], True),
    "single": (["--placement", "single"], False),
    "single/dds": (["--placement", "single", "--no-in-process"], True),
    "2": (["--placement", "2"], False),
}


def scenario_for(n: int, tmp: Path) -> Path:
    path = tmp / f"n{n}.yaml"
    if n == 5:
        doc = yaml.safe_load((ROOT / "config/paper/a_leader_only.yaml").read_text())
        doc["time"]["duration"] = DURATION[n]
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
        return path
    subprocess.run(
        [
            *cli(),
            "scenario",
            "generate",
            "--agents",
            str(n),
            "--dim",
            "3",
            "--graph",
            "random",
            "--seed",
            "1",
            "--duration",
            str(DURATION.get(n, 1.0)),
            "--out",
            str(path),
        ],
        check=True,
        capture_output=True,
    )
    return path


def run_case(path: Path, out: Path, options: list[str], record: bool) -> dict:
    try:
        run = binform_run(path, out, *options, *([] if record else ["--no-record"]))
    except RuntimeError as exc:  # the launcher's own "error:" line names what failed
        lines = str(exc).splitlines()
        return {"error": next((line for line in lines if line.startswith("error:")), lines[-1])}
    steps = run.steps_done
    return {
        "steps_per_s": run.steps_per_s,
        "startup_s": run.startup_s,
        "cpu_ms_per_step": 1e3 * sum(run.cpu_s.values()) / steps,
        "peak_rss_mb": max(run.peak_rss_mb.values()),
        "processes": len(run.placement),
    }


def main() -> int:
    from transport_floor import floor_rate

    from binform_sim.run.dds_profile import write_profiles
    from binform_sim.run.domains import claimed_domain
    from binform_sim.run.environment import ros_environment
    from binform_sim.run.plan import AUTO_PER_NODE_MAX, RunOptions, step_topics
    from binform_sim.scenario import load_scenario

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agents", type=int, nargs="+", default=[5, 20, 50, 100, 200])
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp_dir, claimed_domain() as domain:
        tmp = Path(tmp_dir)
        env = ros_environment(domain, RunOptions(out=tmp), write_profiles(tmp / "profiles.xml"))
        print(
            f"{'N':>3} {'placement':>10} {'recorded':>8} {'steps/s':>8} {'/ref':>5} "
            f"{'floor':>6} {'/floor':>6} {'CPU ms/step':>11} {'peak RSS MB':>11} "
            f"{'start-up s':>10} {'msg/s':>7}   (reference steps/s)",
            flush=True,
        )
        for n in args.agents:
            path = scenario_for(n, tmp)
            s = load_scenario(path)
            reference = reference_rate(path)
            per_step = len(step_topics(s))
            placements = [
                p
                for p in PLACEMENTS
                if (p != "per-node" or n <= AUTO_PER_NODE_MAX)
                and (p != "2" or n <= 50)
                and (p != "single/dds" or n <= DDS_MAX_AGENTS)
            ]
            if n > DDS_MAX_AGENTS:
                print(
                    f"{n:3d} single/dds: not measured (over DDS, more than {DDS_MAX_AGENTS} "
                    "agents: its no-math floor was still starting after 4 minutes)"
                )
            for placement in placements:
                options, over_dds = PLACEMENTS[placement]
                for record in (True, False):
                    run = run_case(path, tmp / "run", options, record)
                    floor = (
                        floor_rate(path, s.steps + 1, record, env, False, options[1])[0]
                        if over_dds
                        else None
                    )
                    row = {
                        "agents": n,
                        "placement": placement,
                        "recorded": record,
                        "reference_steps_per_s": reference,
                        "floor_steps_per_s": floor,
                        "messages_per_step": per_step,
                        **run,
                    }
                    rows.append(row)
                    if "error" in run:
                        print(f"{n:3d} {placement:>10} {record!s:>8} error: {run['error']}")
                        continue
                    rate = run["steps_per_s"]
                    floors = f"{floor:6.0f} {rate / floor:6.2f}" if floor else f"{'-':>6} {'-':>6}"
                    print(
                        f"{n:3d} {placement:>10} {record!s:>8} {rate:8.0f} "
                        f"{rate / reference:5.2f} {floors} {run['cpu_ms_per_step']:11.2f} "
                        f"{run['peak_rss_mb']:11.0f} {run['startup_s']:10.1f} "
                        f"{rate * per_step:7.0f}   ({reference:.0f})",
                        flush=True,
                    )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
