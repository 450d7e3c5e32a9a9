"""The run pipeline that ``binform run`` and launch scripts share: check everything that can
refuse, claim the domain, write DIR, start the nodes (binform_sim.run.launcher), then make
sure of the bag (recover it if its recorder died), write run.json and analyse the run."""

from __future__ import annotations

import contextlib
import ipaddress
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from binform_common import topics
from binform_common.exit_codes import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_INVALID,
    EXIT_OK,
    EXIT_PEER_TIMEOUT,
    exit_text,
)
from binform_sim.bag import recovery
from binform_sim.bag.info import incomplete_topics, recovered_text, topic_counts
from binform_sim.commands.scenario_input import describe, seconds
from binform_sim.run.capacity import available_mb, memory_problem
from binform_sim.run.description import LaunchDescription
from binform_sim.run.domains import claimed_domain, domain_problem, reserved_for_us
from binform_sim.run.environment import ros_environment
from binform_sim.run.launcher import Launcher
from binform_sim.run.outdir import out_problem
from binform_sim.run.plan import (
    AUTO_PER_NODE_MAX,
    RECORDER,
    RunOptions,
    bag_topics,
    node_names,
    processes,
    step_topics,
)
from binform_sim.run.progress import Progress
from binform_sim.scenario import Scenario
from binform_sim.scenario.realtime import realtime_problems
from binform_sim.view.config import DEFAULT_PORT

LABEL = r"[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
HOST_NAME = re.compile(rf"(?=.{{1,253}}$){LABEL}(\.{LABEL})*")  # RFC 1123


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


def run_out_problem(out: Path, overwrite: bool) -> str | None:
    """Why ``out`` cannot take this run's files (checked before anything is written)."""
    held = sorted(name for name in RUN_FILES if (out / name).exists())
    return out_problem(out, held, "run", overwrite)


def write_atomically(path: Path, text: str) -> None:
    """``text`` into ``path`` whole or not at all (a temporary file, then a rename)."""
    temporary = path.with_name(f".{path.name}.tmp")
    try:
        temporary.write_text(text)
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def save_summary(out: Path, summary: dict[str, Any]) -> bool:
    """DIR/run.json, whole or not at all; False (and one line) if it cannot be written."""
    try:
        write_atomically(out / "run.json", json.dumps(summary, indent=2) + "\n")
    except OSError as exc:
        print(f"error: cannot write {out / 'run.json'}: {exc.strerror}", file=sys.stderr)
        return False
    return True


def settle_bag(bag: Path, scenario: Scenario, summary: dict[str, Any], mode: str) -> str | None:
    """After the run: recover a bag its recorder did not close, and take the true count of
    complete steps from the bag (the plant's progress lines lag, and stop if it is killed).
    Returns a line for the user when the bag needed recovery, or could not get it."""
    steps = [topic for topic, _ in step_topics(scenario)]
    summary["steps_done_from"] = "plant progress (a lower bound)"
    note = None
    if recovery.unclosed_files(bag):
        try:
            result = recovery.recover(bag)
        except OSError as exc:
            summary["bag_recovered"] = False
            return (
                f"the recorder did not close the bag, and it cannot be rebuilt here "
                f"({exc.strerror}): free space, then run `binform bag recover {bag}`"
            )
        summary["bag_recovered"] = True
        note = (
            f"the recorder did not close the bag: {recovered_text(result)} (binform bag "
            f"recover); steps 0..{result.complete_steps(steps) - 1} are complete in {bag}"
        )
    if mode == "realtime":  # topics at their own rates: the plant's count stands
        return note
    with contextlib.suppress(Exception):  # an unreadable bag: keep the plant's count
        counts = topic_counts(bag)
        summary["steps_done"] = min(counts.get(topic, 0) for topic in steps)
        summary["steps_done_from"] = "bag"
    return note


PROBE_MODULE = "binform_sim.tools.domain_probe"


def domain_users(domain: int, options: RunOptions, scenario: Scenario) -> str | None:
    """Why an explicitly given domain cannot take the run: something there already publishes
    one of its topics (another run on another machine, a bag replay, a tool). Other nodes
    there (a monitor, a bridge) are only noted. Asked in a child process (no rclpy here)."""
    names = [topic for topic, _ in bag_topics(scenario)] + [topics.READY, topics.RECORDED]
    probe = subprocess.run(
        [sys.executable, "-m", PROBE_MODULE, *names],
        env=ros_environment(domain, options, None),
        capture_output=True,
        text=True,
        timeout=60,
    )
    if probe.returncode != 0:
        return None  # the run's own start-up check still refuses foreign publishers
    report = json.loads(probe.stdout.strip().splitlines()[-1])
    if report["publishers"]:
        taken = "; ".join(f"{t} by {', '.join(n)}" for t, n in report["publishers"].items())
        return (
            f"ROS_DOMAIN_ID {domain} is in use: its topics are published already ({taken}); "
            f"choose another --domain-id, or leave it out for a free one"
        )
    if report["nodes"]:
        print(
            f"note: ROS_DOMAIN_ID {domain} has other nodes ({', '.join(report['nodes'][:5])}"
            f"{', ...' if len(report['nodes']) > 5 else ''}); none publishes this run's topics",
            file=sys.stderr,
        )
    return None


def prepare_out(out: Path, scenario_text: str) -> None:
    """--overwrite: remove the earlier run's files (nothing else); DIR/scenario.yaml."""
    for name in RUN_FILES:
        old = out / name
        if old.is_dir():
            shutil.rmtree(old)
        elif old.exists():
            old.unlink()
    out.mkdir(parents=True, exist_ok=True)
    (out / "scenario.yaml").write_text(scenario_text)


def capacity_problem(description: LaunchDescription) -> str | None:
    """Why the run's processes would not fit in this machine's memory (None if they do)."""
    free = available_mb()
    if free is None:
        return None
    scenario = description.scenario
    single = processes(node_names(scenario, description.options.record), "single", scenario.n)
    return memory_problem(description.placement(), scenario.n, single, free)


def view_problem(port: int | None) -> str | None:
    """--view PORT: a TCP port a browser can name (None: no view)."""
    if port is None or 1 <= port <= 65535:
        return None
    return f"--view {port}: give a TCP port 1..65535 (default {DEFAULT_PORT})"


def pace_problem(options: RunOptions, dt: float) -> str | None:
    """--pace R: lockstep only, positive, and a step's wall time dt / R well inside the
    time a node waits for its inputs (--timeout)."""
    if options.pace == 0:
        return None
    if not options.pace > 0 or not math.isfinite(options.pace):
        return (
            f"--pace {options.pace:g}: give a positive number of simulated seconds per wall second"
        )
    if options.mode == "realtime":
        return "--pace is for lockstep runs; a realtime run keeps time with --real-time-factor"
    if dt / options.pace > options.timeout_s / 2:
        return (
            f"--pace {options.pace:g}: a step of dt = {dt:g} s would take {dt / options.pace:g} s "
            f"of wall time, over half of --timeout {options.timeout_s:g} s; raise --pace or "
            f"--timeout"
        )
    return None


def placement_problem(description: LaunchDescription) -> str | None:
    """A --placement that names no placement (RunOptions.placement)."""
    try:
        description.placement()
    except ValueError as exc:
        return str(exc)
    return None


def prefix_problem(description: LaunchDescription) -> str | None:
    """A --prefix (RunOptions.prefixes) that names no process the launcher starts."""
    started = [*description.placement(), *(n.name for n in description.started() if not n.in_loop)]
    unknown = sorted(set(description.options.prefixes) - set(started))
    if unknown:
        return (
            f"--prefix {unknown[0]}=...: this run has no process {unknown[0]!r} (its "
            f"processes: {', '.join(started)})"
        )
    for process, command in description.options.prefixes.items():
        if command and shutil.which(command[0]) is None:
            return (
                f"--prefix {process}={' '.join(command)}: {command[0]!r} is not a program "
                f"found on PATH; give its full path"
            )
    return None


def static_peers_problem(peers: str) -> str | None:
    """--static-peers "IP;IP;...": every entry an IP address or a host name (ROS_STATIC_PEERS;
    rmw ends every node with a traceback on anything else)."""
    if not peers:
        return None
    for entry in peers.split(";"):
        if not (_is_address(entry) or HOST_NAME.fullmatch(entry)):
            return (
                f"--static-peers {peers!r}: {entry!r} is not an IP address or a host name; "
                f'give them separated by ";" without spaces, e.g. "10.0.0.2;10.0.0.3"'
            )
    return None


def _is_address(text: str) -> bool:
    try:
        ipaddress.ip_address(text)
    except ValueError:
        return False
    return True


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
    """The progress bar's steps and step length: the plant's, in either mode (a run of K
    steps shows K, and T = K dt, though the plant publishes K + 1 samples)."""
    if mode != "realtime":
        return scenario.steps, scenario.dt
    rates = scenario.rates
    return rates.plant_steps(scenario.duration), 1.0 / rates.plant_rate_hz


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


def analyzed(out: Path, tolerance: float, summary: dict[str, Any]) -> dict[str, Any]:
    """The metrics of the finished run in ``out`` (metrics.json, figures, report.md written);
    the analysis, and with it matplotlib, is imported only for a run that is analysed."""
    from binform_sim.analysis.report import analyze_run  # noqa: PLC0415

    return analyze_run(out, tolerance, run_info=summary)


def unanalyzed(out: Path) -> int:
    """The end of a run asked not to be analysed (``--no-analysis``): where its bag is."""
    print(f"bag: {out / 'bag'}\nnot analysed (--no-analysis): run `binform analyze {out}`")
    return EXIT_OK


def finish_realtime(description: LaunchDescription, summary: dict[str, Any], out: Path) -> int:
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
    if not description.options.record:
        return EXIT_OK
    if not description.options.analyze:
        return unanalyzed(out)
    started = time.monotonic()
    metrics = analyzed(out, description.tolerance, summary)
    summary["analysis_s"] = time.monotonic() - started
    if not save_summary(out, summary):
        return EXIT_FAILED
    fe = metrics["formation_error"]
    print(
        f"bag: {out / 'bag'}\nmetrics: {out}/metrics.json, report: {out}/report.md "
        f"(resampled at the odometry rate: tail max |z~| = {fe['tail_max']:.4g}, "
        f"settles below {description.tolerance:g} at t = {seconds(fe['settling_time'])})"
    )
    return EXIT_OK


def launch(description: LaunchDescription) -> int:
    """Run ``description`` to the end: the exit code of ``binform run`` (0, 1, 2, 130)."""
    scenario, options = description.scenario, description.options
    out = options.out
    problem = (
        placement_problem(description)
        or prefix_problem(description)
        or run_out_problem(out, description.overwrite)
        or domain_problem(options.domain_id)
        or view_problem(options.view_port)
        or static_peers_problem(options.static_peers)
        or pace_problem(options, description.scenario.dt)
        or capacity_problem(description)
    )
    if problem is not None:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_INVALID
    try:
        with claimed_domain(options.domain_id) as domain:
            explicit = options.domain_id is not None and not reserved_for_us(domain)
            problem = domain_users(domain, options, scenario) if explicit else None
            if problem is not None:
                print(f"error: {problem}", file=sys.stderr)
                return EXIT_INVALID
            prepare_out(out, description.scenario_text)
            print(describe(scenario), file=sys.stderr)
            launcher = Launcher(description)  # its placement said before the bar shows
            print(placement_text(launcher.placement, options.placement), file=sys.stderr)
            if options.mode == "realtime":
                print(
                    f"realtime on ROS_DOMAIN_ID {domain}: an agent that dies may be "
                    f"started again from {out}/params (docs/tutorials/realtime.md)",
                    file=sys.stderr,
                )
            with Progress(*progress_steps(scenario, options.mode), quiet=options.quiet) as bar:
                # the plant reports samples done of K + 1; the bar shows steps and t of the last
                launcher.on_progress = lambda done, total: bar.update(max(0, done - 1), total - 1)
                summary = launcher.run(domain)
    except RuntimeError as exc:  # the domain: held by another run, or none free
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except OSError as exc:  # writing DIR's files, starting a process
        print(f"error: cannot write {exc.filename or out}: {exc.strerror}", file=sys.stderr)
        return EXIT_FAILED
    return finish(description, launcher, summary)


# How a node ends that waited on another, or was stopped by the launcher after a failure
# elsewhere (SIGINT, then SIGTERM): not a cause of its own.
WAITED = {EXIT_PEER_TIMEOUT, EXIT_INTERRUPTED, -signal.SIGINT, -signal.SIGTERM}


def report_failures(launcher: Launcher, summary: dict[str, Any], out: Path) -> None:
    """The failed processes, the cause first with its last lines: the processes that failed
    by themselves or, when every failed one only timed out waiting, the one their stalls
    waited on (paused, hung, starved: it may not have failed at all); then one line naming
    the processes that only waited or were stopped after it."""
    failed, codes = summary["failed"], summary["exit_codes"]
    process_of = {node: p.name for p in launcher.nodes for node in p.nodes}
    killed = set(summary["killed_after_stop"])  # SIGKILLed by the stop: it did not stop

    def ended(name: str) -> str:
        if name in killed:
            return "killed by the launcher: it did not stop"
        return exit_text(codes.get(name))

    causes = [n for n in failed if codes[n] not in WAITED and n not in killed]
    if not causes:
        stalled_on = sorted({process_of.get(n, n) for n in summary["stalls_waited_on"]})
        for name in stalled_on:
            tail = "\n    ".join(launcher.tail(name))
            print(
                f"error: the run stalled waiting on {launcher.label(name)}: it stopped "
                f"answering (paused, hung, or starved of CPU), and the nodes waiting on it "
                f"timed out (--timeout)"
                + (f"; it ended: {ended(name)}" if codes.get(name) else "")
                + f"; last lines of {out}/logs/{name}.log:\n    {tail}",
                file=sys.stderr,
            )
        causes = [] if stalled_on else failed
        failed = [n for n in failed if n not in stalled_on]
    for name in causes:
        tail = "\n    ".join(launcher.tail(name))
        print(
            f"error: {launcher.label(name)} failed ({ended(name)}); "
            f"last lines of {out}/logs/{name}.log:\n    {tail}",
            file=sys.stderr,
        )
    after = [f"{launcher.label(n)} ({ended(n)})" for n in failed if n not in causes]
    if after:
        print(
            f"error: then stopped (timed out waiting, or by the launcher): {', '.join(after)}; "
            f"their logs are in {out}/logs",
            file=sys.stderr,
        )


def finish(description: LaunchDescription, launcher: Launcher, summary: dict[str, Any]) -> int:
    """After the nodes: the bag made sure of, run.json, what happened, the analysis."""
    scenario, options = description.scenario, description.options
    out, bag = options.out, options.out / "bag"
    steps = scenario.steps  # K steps: the plant publishes K + 1 samples, t_0 .. t_K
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
    if description.changes:
        summary["set"] = list(description.changes)
    if options.mode == "realtime":
        summary.update(realtime_summary(scenario, plant_wall))
    bag_note = settle_bag(bag, scenario, summary, options.mode) if options.record else None
    saved = save_summary(out, summary)  # if not (a full disk): every other cause still said
    if bag_note is not None:
        print(f"note: {bag_note}", file=sys.stderr)
    if summary["failed"]:
        report_failures(launcher, summary, out)
        return EXIT_FAILED
    if not saved:
        return EXIT_FAILED
    if summary["interrupted"]:
        print(
            f"interrupted after {max(0, summary['steps_done'] - 1)} of {steps} steps"
            + (f"; the bag in {bag} is closed and readable" if options.record else ""),
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    if options.mode == "realtime":
        return finish_realtime(description, summary, out)
    print(
        f"{steps} steps in {plant_wall:.1f} s ({summary['steps_per_s']:.0f} steps/s) after a "
        f"start-up of {summary['startup_s']:.1f} s (spawn, discovery, every node ready), on "
        f"ROS_DOMAIN_ID {summary['domain_id']}",
        file=sys.stderr,
    )
    stalls = summary["stalls_s"]
    if stalls:
        longest = max(max(v) for v in stalls.values())
        waited_on = ", ".join(summary["stalls_waited_on"]) or "unknown"
        print(
            f"note: {sum(map(len, stalls.values()))} wait(s) over 1 s during the run "
            f"(longest {longest:.1f} s), waiting on {waited_on}; see 'stall:' in {out}/logs",
            file=sys.stderr,
        )
    for name, pauses in summary["not_running_s"].items():
        print(
            f"note: {name} did not run for {max(pauses):.1f} s (paused, or starved of CPU)",
            file=sys.stderr,
        )
    for name, code in summary["added_nodes_exit_codes"].items():
        if code not in (0, None, -signal.SIGINT):
            print(
                f"note: {name} (added, outside the loop) ended with {exit_text(code)}",
                file=sys.stderr,
            )
    if not options.record:
        return EXIT_OK
    short = incomplete_topics(bag, scenario.steps + 1)
    if short:
        log = next(
            (p for p, hosted in summary["placement"].items() if RECORDER in hosted), RECORDER
        )
        print(f"error: the bag lacks steps: {short}; see {out}/logs/{log}.log", file=sys.stderr)
        return EXIT_FAILED
    if not options.analyze:
        return unanalyzed(out)
    started = time.monotonic()
    try:
        metrics = analyzed(out, description.tolerance, summary)
    except OSError as exc:
        print(
            f"error: cannot write the analysis ({exc.filename}: {exc.strerror}); the bag is "
            f"complete: run `binform analyze {out}` when there is room",
            file=sys.stderr,
        )
        return EXIT_FAILED
    summary["analysis_s"] = time.monotonic() - started
    if not save_summary(out, summary):
        return EXIT_FAILED
    fe = metrics["formation_error"]
    print(
        f"bag: {bag}\nmetrics: {out}/metrics.json, report: {out}/report.md "
        f"(tail max |z~| = {fe['tail_max']:.4g}, "
        f"settles below {description.tolerance:g} at t = {seconds(fe['settling_time'])}; "
        f"analysis {summary['analysis_s']:.1f} s)"
    )
    return EXIT_OK
