"""``binform run``: the distributed run, its bag checked, then its analysis."""

from __future__ import annotations

import argparse
import json
import shlex
import shutil
import sys
import time
from pathlib import Path

from binform_sim.analysis.report import analyze_run
from binform_sim.bag.info import incomplete_topics
from binform_sim.commands.scenario_input import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_INVALID,
    EXIT_OK,
    describe,
    load_or_exit,
    seconds,
)
from binform_sim.run.domains import claimed_domain
from binform_sim.run.launcher import Launcher
from binform_sim.run.plan import AUTO_PER_NODE_MAX, RunOptions, node_names, processes
from binform_sim.run.progress import Progress
from binform_sim.scenario import Scenario


def placement_text(placement: dict[str, list[str]], asked: str) -> str:
    """One line: how the run's nodes are placed in processes, and why."""
    nodes = sum(len(hosted) for hosted in placement.values())
    if all(len(hosted) == 1 for hosted in placement.values()):
        return f"placement: {nodes} nodes, each its own process"
    why = (
        f" (auto: more than {AUTO_PER_NODE_MAX} agents; --placement per-node for one "
        "process per node)"
        if asked == "auto"
        else ""
    )
    count = len(placement)
    return f"placement: {nodes} nodes in {count} component container{'s' if count > 1 else ''}{why}"


def prefixes_of(args: argparse.Namespace, scenario: Scenario) -> dict[str, list[str]]:
    """--prefix NAME=COMMAND, checked against the run's processes (ValueError otherwise)."""
    placed = processes(node_names(scenario, not args.no_record), args.placement, scenario.n)
    prefixes: dict[str, list[str]] = {}
    for item in args.prefix or []:
        name, sep, command = item.partition("=")
        if not sep or not command.strip():
            raise ValueError(
                f"--prefix {item!r}: give PROCESS=COMMAND, e.g. agent_2='ip netns exec host_2'"
            )
        if name not in placed:
            raise ValueError(
                f"--prefix {item!r}: this run has no process {name!r} (its "
                f"processes: {', '.join(placed)})"
            )
        prefixes[name] = shlex.split(command)
    return prefixes


def cmd_run(args: argparse.Namespace) -> int:
    scenario = load_or_exit(args.scenario)
    try:
        prefixes = prefixes_of(args, scenario)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    out = Path(args.out)
    bag = out / "bag"
    if bag.exists():
        if not args.overwrite:
            print(f"error: {bag} exists; choose another --out or pass --overwrite", file=sys.stderr)
            return EXIT_INVALID
        shutil.rmtree(bag)
    out.mkdir(parents=True, exist_ok=True)
    text = Path(args.scenario).read_text()
    (out / "scenario.yaml").write_text(text)
    options = RunOptions(
        out=out,
        record=not args.no_record,
        timeout_s=args.timeout,
        startup_timeout_s=args.startup_timeout,
        domain_id=args.domain_id,
        localhost_only=not args.subnet,
        transport=args.transport,
        quiet=args.quiet,
        compression=args.compression,
        placement=args.placement,
        prefixes=prefixes,
        static_peers=args.static_peers,
    )
    print(describe(scenario), file=sys.stderr)
    try:
        with (
            claimed_domain(args.domain_id) as domain,
            Progress(scenario.steps + 1, scenario.dt, quiet=args.quiet) as bar,
        ):
            launcher = Launcher(scenario, text, options, on_progress=bar.update)
            print(placement_text(launcher.placement, args.placement), file=sys.stderr)
            summary = launcher.run(domain)
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    steps = scenario.steps + 1
    plant_wall = summary["plant_wall_s"]
    summary.update(
        {
            "kind": "distributed",
            "scenario": scenario.name,
            "dt": scenario.dt,
            "duration": scenario.duration,
            "steps": scenario.steps,
            "steps_per_s": steps / plant_wall if plant_wall else None,
        }
    )
    (out / "run.json").write_text(json.dumps(summary, indent=2) + "\n")
    if summary["failed"]:
        for name in summary["failed"]:
            tail = "\n    ".join(launcher.tail(name)[-8:])
            print(
                f"error: {launcher.label(name)} failed (exit {summary['exit_codes'][name]}); "
                f"last lines of {out}/logs/{name}.log:\n    {tail}",
                file=sys.stderr,
            )
        return EXIT_FAILED
    if summary["interrupted"]:
        print(
            f"interrupted after {summary['steps_done']} of {steps} steps; "
            f"the bag in {bag} is closed and readable",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    print(
        f"{steps} steps in {plant_wall:.1f} s ({summary['steps_per_s']:.0f} steps/s) after a "
        f"start-up of {summary['startup_s']:.1f} s (spawn, discovery, every node ready), on "
        f"ROS_DOMAIN_ID {summary['domain_id']}",
        file=sys.stderr,
    )
    stalls = summary["stalls_s"]
    if stalls:
        longest, name = max((max(v), k) for k, v in stalls.items())
        print(
            f"note: {sum(map(len, stalls.values()))} wait(s) over 1 s during the run "
            f"(longest {longest:.1f} s, {name}); see 'stall:' in {out}/logs",
            file=sys.stderr,
        )
    if args.no_record:
        return EXIT_OK
    short = incomplete_topics(bag, scenario.steps + 1)
    if short:
        log = next(p for p, hosted in summary["placement"].items() if "recorder" in hosted)
        print(f"error: the bag lacks steps: {short}; see {out}/logs/{log}.log", file=sys.stderr)
        return EXIT_FAILED

    started = time.monotonic()
    metrics = analyze_run(out, args.tolerance, run_info=summary)
    summary["analysis_s"] = time.monotonic() - started
    (out / "run.json").write_text(json.dumps(summary, indent=2) + "\n")
    fe = metrics["formation_error"]
    print(
        f"bag: {bag}\nmetrics: {out}/metrics.json, report: {out}/report.md "
        f"(tail max |z~| = {fe['tail_max']:.4g}, "
        f"settles below {args.tolerance:g} at t = {seconds(fe['settling_time'])}; "
        f"analysis {summary['analysis_s']:.1f} s)"
    )
    return EXIT_OK
