"""``binform run``: the distributed run, its bag checked, then its analysis."""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import signal
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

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
from binform_sim.run.domains import claimed_domain, domain_problem
from binform_sim.run.launcher import Launcher
from binform_sim.run.plan import AUTO_PER_NODE_MAX, RunOptions, node_names, processes
from binform_sim.run.progress import Progress
from binform_sim.scenario import Scenario
from binform_sim.scenario.realtime import realtime_problems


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


RUN_FILES = (
    "bag",
    "params",
    "logs",
    "figures",
    "run.json",
    "metrics.json",
    "report.md",
    "scenario.yaml",
    "trajectory.npz",
)  # what a run writes into its --out


def out_problem(out: Path, overwrite: bool) -> str | None:
    """Why ``out`` cannot take this run's files (checked before anything is written)."""
    if out.exists() and not out.is_dir():
        return f"--out {out} is a file, not a directory; choose a directory"
    held = sorted(name for name in RUN_FILES if (out / name).exists())
    if held and not overwrite:
        return (
            f"--out {out} already holds a run ({', '.join(held)}); choose another --out "
            f"or pass --overwrite to replace it"
        )
    existing = out
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
        return f"--out {out}: cannot write in {existing} (read-only or not permitted)"
    return None


def write_atomically(path: Path, text: str) -> None:
    """``text`` into ``path`` whole or not at all (a temporary file, then a rename)."""
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_text(text)
    os.replace(temporary, path)


def save_summary(out: Path, summary: dict[str, Any]) -> bool:
    """DIR/run.json, whole or not at all; False (and one line) if it cannot be written."""
    try:
        write_atomically(out / "run.json", json.dumps(summary, indent=2) + "\n")
    except OSError as exc:
        print(f"error: cannot write {out / 'run.json'}: {exc.strerror}", file=sys.stderr)
        return False
    return True


def exit_text(code: int | None) -> str:
    """How a process ended: 'exit 3', or 'killed by SIGKILL' for a signal."""
    if code is not None and code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit {code}"


def with_factor(scenario: Scenario, factor: float | None) -> tuple[Scenario, str | None]:
    """The scenario with ``--real-time-factor`` applied to its realtime rates, or why not."""
    rates = scenario.rates
    if factor is not None:
        rates = replace(rates, real_time_factor=float(factor))
    problems = realtime_problems(rates, scenario.duration)
    if problems:
        where, message, fix = problems[0]
        given = f"--real-time-factor {factor:g}: " if factor is not None else "--mode realtime: "
        return scenario, f"{given}{where} {message} Fix: {fix}"
    return replace(scenario, realtime=rates), None


def progress_steps(scenario: Scenario, mode: str) -> tuple[int, float]:
    """The progress bar's steps and step length: the plant's, in either mode."""
    if mode != "realtime":
        return scenario.steps + 1, scenario.dt
    rates = scenario.rates
    return rates.plant_steps(scenario.duration) + 1, 1.0 / rates.plant_rate_hz


def realtime_summary(scenario: Scenario, plant_wall: float | None) -> dict[str, Any]:
    """run.json's realtime keys: the rates, and the real-time factor achieved."""
    rates = scenario.rates
    return {
        "kind": "distributed-realtime",
        "mode": "realtime",
        "dt": 1.0 / rates.plant_rate_hz,
        "steps": rates.plant_steps(scenario.duration),
        "steps_per_s": None,
        "rates": {
            "plant_rate_hz": rates.plant_rate_hz,
            "odom_rate_hz": rates.odom_rate_hz,
            "sensor_rate_hz": rates.sensor_rate_hz,
            "control_rate_hz": rates.control_rate_hz,
            "real_time_factor": rates.real_time_factor,
            "command_timeout_s": rates.command_timeout_s,
        },
        "achieved_real_time_factor": scenario.duration / plant_wall if plant_wall else None,
    }


def realtime_text(stats: dict[str, Any]) -> str:
    """One line per timed node: age at use, jitter, overruns, stale (missed) and late."""
    lines = []
    for name, st in stats.items():
        age = st.get("age_at_use") or {}

        def ms(value: Any) -> str:
            return f"{value * 1e3:.1f}" if isinstance(value, (int, float)) else "-"

        lines.append(
            f"  {name}: age at use mean {ms(age.get('mean_s'))} / p99 {ms(age.get('p99_s'))} / "
            f"max {ms(age.get('max_s'))} ms, jitter rms {ms(st.get('jitter_rms_s'))} ms, "
            f"{st.get('overruns')} overruns of {st.get('ticks')} ticks, "
            f"{st.get('stale')} stale uses (missed), {st.get('late')} late"
        )
    return "\n".join(lines)


def finish_realtime(args: argparse.Namespace, summary: dict[str, Any], out: Path) -> int:
    """The end of a realtime run: its timing figures, then the analysis of its bag."""
    wall = summary["plant_wall_s"]
    print(
        f"realtime: {summary['duration']:g} s simulated in {wall:.1f} s "
        f"(r = {summary['rates']['real_time_factor']:g} asked, "
        f"{summary['achieved_real_time_factor']:.3f} achieved) after a start-up of "
        f"{summary['startup_s']:.1f} s, on ROS_DOMAIN_ID {summary['domain_id']}\n"
        + realtime_text(summary.get("realtime", {})),
        file=sys.stderr,
    )
    if args.no_record:
        return EXIT_OK
    started = time.monotonic()
    metrics = analyze_run(out, args.tolerance, run_info=summary)
    summary["analysis_s"] = time.monotonic() - started
    if not save_summary(out, summary):
        return EXIT_FAILED
    fe = metrics["formation_error"]
    print(
        f"bag: {out / 'bag'}\nmetrics: {out}/metrics.json, report: {out}/report.md "
        f"(resampled at the odometry rate: tail max |z~| = {fe['tail_max']:.4g}, "
        f"settles below {args.tolerance:g} at t = {seconds(fe['settling_time'])})"
    )
    return EXIT_OK


def cmd_run(args: argparse.Namespace) -> int:
    scenario = load_or_exit(args.scenario)
    if args.real_time_factor is not None and args.mode != "realtime":
        print("error: --real-time-factor needs --mode realtime", file=sys.stderr)
        return EXIT_INVALID
    if args.mode == "realtime":
        scenario, problem = with_factor(scenario, args.real_time_factor)
        if problem is not None:
            print(f"error: {problem}", file=sys.stderr)
            return EXIT_INVALID
    try:
        prefixes = prefixes_of(args, scenario)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    out = Path(args.out)
    problem = out_problem(out, args.overwrite) or domain_problem(args.domain_id)
    if problem is not None:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_INVALID
    try:
        for name in RUN_FILES:  # --overwrite: the earlier run's files, nothing else
            old = out / name
            if old.is_dir():
                shutil.rmtree(old)
            elif old.exists():
                old.unlink()
        out.mkdir(parents=True, exist_ok=True)
        text = Path(args.scenario).read_text()
        (out / "scenario.yaml").write_text(text)
    except OSError as exc:
        print(f"error: cannot write {exc.filename or out}: {exc.strerror}", file=sys.stderr)
        return EXIT_FAILED
    bag = out / "bag"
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
        mode=args.mode,
    )
    print(describe(scenario), file=sys.stderr)
    try:
        with (
            claimed_domain(args.domain_id) as domain,
            Progress(*progress_steps(scenario, args.mode), quiet=args.quiet) as bar,
        ):
            launcher = Launcher(scenario, text, options, on_progress=bar.update)
            print(placement_text(launcher.placement, args.placement), file=sys.stderr)
            if args.mode == "realtime":
                print(
                    f"realtime on ROS_DOMAIN_ID {domain}: an agent that dies may be started "
                    f"again from {out}/params (README, Realtime mode)",
                    file=sys.stderr,
                )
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
    if args.mode == "realtime":
        summary.update(realtime_summary(scenario, plant_wall))
    if not save_summary(out, summary):
        return EXIT_FAILED
    if summary["failed"]:
        for name in summary["failed"]:
            tail = "\n    ".join(launcher.tail(name)[-8:])
            print(
                f"error: {launcher.label(name)} failed ({exit_text(summary['exit_codes'][name])}); "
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
    if args.mode == "realtime":
        return finish_realtime(args, summary, out)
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
    if not save_summary(out, summary):
        return EXIT_FAILED
    fe = metrics["formation_error"]
    print(
        f"bag: {bag}\nmetrics: {out}/metrics.json, report: {out}/report.md "
        f"(tail max |z~| = {fe['tail_max']:.4g}, "
        f"settles below {args.tolerance:g} at t = {seconds(fe['settling_time'])}; "
        f"analysis {summary['analysis_s']:.1f} s)"
    )
    return EXIT_OK
