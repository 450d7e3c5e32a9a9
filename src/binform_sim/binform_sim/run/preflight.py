"""What can refuse a run before its first byte is written (``binform run`` and launch
scripts): the memory it needs, --view, --pace, --placement, --prefix, --static-peers, the
realtime rates, and a domain whose topics are already published (asked in a child process:
no rclpy here)."""

from __future__ import annotations

import ipaddress
import json
import math
import re
import shutil
import subprocess
import sys
from dataclasses import replace
from typing import Any

from binform_common import topics
from binform_sim.run.capacity import available_mb, memory_problem
from binform_sim.run.description import LaunchDescription
from binform_sim.run.environment import ros_environment
from binform_sim.run.plan import RunOptions, bag_topics, node_names, processes
from binform_sim.scenario import Scenario
from binform_sim.scenario.realtime import realtime_problems
from binform_sim.view.config import DEFAULT_PORT

LABEL = r"[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
HOST_NAME = re.compile(rf"(?=.{{1,253}}$){LABEL}(\.{LABEL})*")  # RFC 1123


def capacity_problem(description: LaunchDescription) -> str | None:
    """Why the run's processes would not fit in this machine's memory (None if they do)."""
    free = available_mb()
    if free is None:
        return None
    scenario = description.scenario
    single = processes(node_names(scenario, description.options.record), "single", scenario.n)
    return memory_problem(description.placement(), scenario.n, single, free)


def namespace_problem(namespace: str) -> str | None:
    """--namespace NAME: a ROS namespace (binform_common.topics.namespace_problem)."""
    problem = topics.namespace_problem(namespace)
    return None if problem is None else f"--namespace: {problem}"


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


PROBE_MODULE = "binform_sim.tools.domain_probe"


def probe_report(domain: int, options: RunOptions, names: list[str]) -> dict[str, Any] | None:
    """The probe's JSON report, or None if it gave none. It prints the report before its
    ROS teardown, so a probe that then hung (ended by its watchdog, exit 1) still answers."""
    try:
        probe = subprocess.run(
            [sys.executable, "-m", PROBE_MODULE, *names],
            env=ros_environment(domain, options, None),
            capture_output=True,
            text=True,
            timeout=60,
        )
    except subprocess.TimeoutExpired:
        return None
    return last_report(probe.stdout)


def last_report(stdout: str) -> dict[str, Any] | None:
    """The last line of the probe's output that is its JSON report, whatever came after."""
    for line in reversed(stdout.splitlines()):
        try:
            report = json.loads(line)
        except ValueError:
            continue
        if isinstance(report, dict) and {"nodes", "publishers"} <= report.keys():
            return report
    return None


def domain_users(domain: int, options: RunOptions, scenario: Scenario) -> str | None:
    """Why an explicitly given domain cannot take the run: something there already publishes
    one of its topics (another run on another machine, a bag replay, a tool). Other nodes
    there (a monitor, a bridge) are only noted. Asked in a child process (no rclpy here)."""
    names = [topic for topic, _ in bag_topics(scenario)] + [topics.READY, topics.RECORDED]
    report = probe_report(domain, options, [topics.namespaced(options.namespace, t) for t in names])
    if report is None:
        print(
            f"note: ROS_DOMAIN_ID {domain} could not be probed before the start; the run's "
            f"own start-up check still refuses foreign publishers of its topics",
            file=sys.stderr,
        )
        return None
    if report["publishers"]:
        taken = "; ".join(f"{t} by {', '.join(n)}" for t, n in report["publishers"].items())
        return (
            f"ROS_DOMAIN_ID {domain} is in use: its topics are published already ({taken}); "
            f"choose another --domain-id or --namespace, or leave --domain-id out for a free one"
        )
    if report["nodes"]:
        print(
            f"note: ROS_DOMAIN_ID {domain} has other nodes ({', '.join(report['nodes'][:5])}"
            f"{', ...' if len(report['nodes']) > 5 else ''}); none publishes this run's topics",
            file=sys.stderr,
        )
    return None
