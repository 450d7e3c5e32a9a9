"""Benchmark: what the live view costs a run, measured in one invocation.

The same short run (paper run A, default placement) in three cases, their order rotated
every repetition: without ``--view``; with ``--view`` and a Foxglove WebSocket client
subscribed to what the shipped layout shows (config/foxglove/binform_layout.json: the
scene, the formation error, five odometry topics, edge 1's sign, agent 1's force); with
``--view`` and a client subscribed to every channel (every topic of the run as well). A view
nobody watches subscribes to nothing. Printed per case: min / median /
max steps/s of the plant sim (run.json) and the view's cost relative to the run without it
(medians); the CPU of the run's own processes per step (less sensitive than steps/s to other
load on the machine) and its change; the view's own CPU; with a client, the messages it
received per second.

    .venv/bin/python benchmarks/view_cost.py [--duration 3] [--repeat 5] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

import yaml

from binform_common.reports import parse_report
from binform_sim.run.summary import RunSummary
from binform_sim.testing import (
    binform_run,
    free_port,
)
from binform_sim.view.client import Watcher

ROOT = Path(__file__).resolve().parent.parent

CASES = ("no view", "view + layout client", "view + all-channel client")
LAYOUT = ROOT / "config" / "foxglove" / "binform_layout.json"


def layout_topics() -> list[str]:
    """The channels the shipped layout's panels subscribe to."""
    config = json.loads(LAYOUT.read_text())["configById"]
    topics = {t for key, c in config.items() if key.startswith("3D!") for t in c["topics"]}
    for key, c in config.items():
        if key.startswith("Plot!"):
            topics |= {p["value"].split(".")[0] for p in c["paths"]}
    return sorted(topics)


def loop_cpu_ms_per_step(run: RunSummary) -> float:
    """CPU of the run's own processes (not the view's) per step, start-up included."""
    return 1000 * sum(run.cpu_s.values()) / (run.steps + 1)


def one(case: str, scenario: Path, out: Path) -> dict[str, float]:
    if case == "no view":
        run = binform_run(scenario, out)
        return {"steps_per_s": run.steps_per_s, "loop_cpu_ms": loop_cpu_ms_per_step(run)}
    port = free_port()
    topics = layout_topics() if case == "view + layout client" else None
    watcher = Watcher(f"ws://127.0.0.1:{port}", topics)
    run = binform_run(scenario, out, "--view", str(port))
    result = {
        "steps_per_s": run.steps_per_s,
        "loop_cpu_ms": loop_cpu_ms_per_step(run),
        "view_cpu_s": float("nan"),
    }
    for line in (out / "logs" / "view.log").read_text().splitlines():
        if (report := parse_report(line)) is not None and report["kind"] == "resources":
            result["view_cpu_s"] = report["cpu_s"]
    if watcher is not None:  # always, since every view case has a client
        seen = watcher.stop()
        result["client_msgs_per_s"] = seen.count() / run.plant_wall_s
        result["client_topics"] = len(seen.messages)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0, help="simulated seconds")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    results: dict[str, list[dict[str, float]]] = {case: [] for case in CASES}
    with tempfile.TemporaryDirectory(prefix="binform_view_cost_") as tmp:
        doc = yaml.safe_load((ROOT / "config" / "paper" / "a_leader_only.yaml").read_text())
        doc["time"]["duration"] = args.duration
        scenario = Path(tmp) / "a.yaml"
        scenario.write_text(yaml.safe_dump(doc, sort_keys=False))
        for r in range(args.repeat):
            order = CASES[r % 3 :] + CASES[: r % 3]
            for case in order:
                results[case].append(one(case, scenario, Path(tmp) / "run"))
                print(f"repetition {r + 1}: {case}: {results[case][-1]}", file=sys.stderr)
    base = statistics.median(x["steps_per_s"] for x in results["no view"])
    print(f"paper run A, {args.duration:g} s simulated, {args.repeat} repetitions per case")
    cpu_base = statistics.median(x["loop_cpu_ms"] for x in results["no view"])
    print(
        "| case | steps/s min / median / max | slowdown (medians) | loop CPU ms/step (median) "
        "| its change | view CPU s | client msg/s |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for case in CASES:
        rates = [x["steps_per_s"] for x in results[case]]
        med = statistics.median(rates)
        cpu = [x["view_cpu_s"] for x in results[case] if "view_cpu_s" in x]
        msgs = [x["client_msgs_per_s"] for x in results[case] if "client_msgs_per_s" in x]
        cpu_text = f"{statistics.median(cpu):.2f}" if cpu else "-"
        msgs_text = f"{statistics.median(msgs):.0f}" if msgs else "-"
        loop = statistics.median(x["loop_cpu_ms"] for x in results[case])
        print(
            f"| {case} | {min(rates):.0f} / {med:.0f} / {max(rates):.0f} | "
            f"{(1 - med / base) * 100:+.1f} % | {loop:.2f} | {(loop / cpu_base - 1) * 100:+.1f} % "
            f"| {cpu_text} | {msgs_text} |"
        )
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
