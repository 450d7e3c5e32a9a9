"""What a distributed run says at its end (``binform run``, launch scripts): the failed
processes with the cause first, the notes of a run that ended well, and how an interrupted
run ended."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

from binform_common.exit_codes import EXIT_INTERRUPTED, EXIT_PEER_TIMEOUT, exit_text
from binform_sim.run.launcher import Launcher
from binform_sim.run.summary import RunSummary


def number(value: float | None, spec: str) -> str:
    """``value`` formatted by ``spec``, or "-" for a figure the run did not give."""
    return "-" if value is None else format(value, spec)


# How a node ends that waited on another, or was stopped by the launcher after a failure
# elsewhere (SIGINT, then SIGTERM): not a cause of its own.
WAITED = {EXIT_PEER_TIMEOUT, EXIT_INTERRUPTED, -signal.SIGINT, -signal.SIGTERM}


def report_failures(launcher: Launcher, summary: RunSummary, out: Path) -> None:
    """The failed processes, the cause first with its last lines: the processes that failed
    by themselves or, when every failed one only timed out waiting, the one their stalls
    waited on (paused, hung, starved: it may not have failed at all); then one line naming
    the processes that only waited or were stopped after it."""
    failed, codes = summary.failed, {**summary.added_nodes_exit_codes, **summary.exit_codes}
    process_of = {node: p.name for p in launcher.nodes for node in p.nodes}
    killed = set(summary.killed_after_stop)  # SIGKILLed by the stop: it did not stop

    def ended(name: str) -> str:
        if name in killed:
            return "killed by the launcher: it did not stop"
        return exit_text(codes.get(name))

    # Not causes: processes the stop reached running (however they then ended: one
    # interrupted while Python started exits 1), and those that only timed out waiting; an
    # added node fails only by ending before the first step, and its exit code is its own.
    stopped = {p.name for p in launcher.nodes if p.stopped} | killed
    added = summary.added_nodes_exit_codes
    causes = [n for n in failed if n in added or (codes[n] not in WAITED and n not in stopped)]
    if not causes:
        stalled_on = sorted({process_of.get(n, n) for n in summary.stalls_waited_on})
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


def notes(summary: RunSummary, out: Path) -> None:
    """What a run that ended well says besides: its rate, its waits and pauses, and how the
    nodes added outside the loop ended."""
    print(
        f"{summary.steps} steps in {number(summary.plant_wall_s, '.1f')} s "
        f"({number(summary.steps_per_s, '.0f')} steps/s) after a start-up of "
        f"{number(summary.startup_s, '.1f')} s (spawn, discovery, every node ready), on "
        f"ROS_DOMAIN_ID {summary.domain_id}",
        file=sys.stderr,
    )
    stalls = summary.stalls_s
    if stalls:
        longest = max(max(v) for v in stalls.values())
        waited_on = ", ".join(summary.stalls_waited_on) or "unknown"
        print(
            f"note: {sum(map(len, stalls.values()))} wait(s) over 1 s during the run "
            f"(longest {longest:.1f} s), waiting on {waited_on}; see 'stall:' in {out}/logs",
            file=sys.stderr,
        )
    for name, pauses in summary.not_running_s.items():
        print(
            f"note: {name} did not run for {max(pauses):.1f} s (paused, or starved of CPU)",
            file=sys.stderr,
        )
    for name in summary.teardown_hung:
        print(
            f"note: {name}'s rclpy teardown hung after its work was done; its watchdog ended "
            f"it (exit 1 in run.json's exit_codes, not a failure: teardown_hung)",
            file=sys.stderr,
        )
    for name, code in summary.added_nodes_exit_codes.items():
        if code not in (0, None, -signal.SIGINT):
            print(
                f"note: {name} (added, outside the loop) ended with {exit_text(code)}",
                file=sys.stderr,
            )


def interrupted_text(summary: RunSummary, bag: Path | None) -> str:
    """What a run stopped by Ctrl-C or SIGTERM says: when (during start-up, or after K of N
    steps) and what the bag holds."""
    if summary.startup_s is None:  # the plant sim never started stepping
        when = "interrupted during start-up, before the first step"
        if bag is None:
            return when
        if not bag.exists():
            return f"{when}; no bag was written"
        return f"{when}; the bag in {bag} is closed and readable, and holds no step"
    steps = f"interrupted after {max(0, summary.steps_done - 1)} of {summary.steps} steps"
    return steps + (f"; the bag in {bag} is closed and readable" if bag is not None else "")
