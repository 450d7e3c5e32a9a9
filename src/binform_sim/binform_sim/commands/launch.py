"""The run pipeline that ``binform run`` and launch scripts share: check everything that can
refuse, claim the domain, write DIR, start the nodes (binform_sim.run.launcher), then make
sure of the bag (recover it if its recorder died), write run.json and analyse the run."""

from __future__ import annotations

import contextlib
import signal
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from binform_common import files
from binform_common.exit_codes import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_INVALID,
    EXIT_OK,
)
from binform_common.files import cannot_write
from binform_common.topics import namespaced
from binform_sim.bag import recovery
from binform_sim.bag.checks import incomplete_topics, topic_counts
from binform_sim.bag.recover_command import recovered_text
from binform_sim.commands.run_report import interrupted_text, notes, number, report_failures
from binform_sim.commands.scenario_input import describe, seconds
from binform_sim.run.description import LaunchDescription
from binform_sim.run.domains import claimed_domain, domain_problem, reserved_for_us
from binform_sim.run.launcher import Launcher
from binform_sim.run.outdir import RESERVE, RUN_FILES, clear, prepare_out, run_out_problem
from binform_sim.run.plan import AUTO_PER_NODE_MAX, RECORDER, RunOptions, step_topics
from binform_sim.run.preflight import (
    capacity_problem,
    domain_users,
    namespace_problem,
    pace_problem,
    placement_problem,
    prefix_problem,
    static_peers_problem,
    view_problem,
)
from binform_sim.run.progress import Progress, progress_steps
from binform_sim.run.realtime_report import realtime_text
from binform_sim.run.summary import RunSummary, save_summary, unsaved_summary
from binform_sim.scenario import Scenario
from binform_sim.view.layout import LAYOUT_FILE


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


@dataclass(frozen=True)
class SettledBag:
    """What the bag says after the run: the complete steps it holds (None: the plant's count
    stands), whether it needed recovery (None: it did not), and a line for the user."""

    steps_done: int | None = None
    recovered: bool | None = None
    note: str | None = None

    def into(self, summary: RunSummary) -> RunSummary:
        """``summary`` with the bag's count of steps and its recovery."""
        summary = replace(summary, bag_recovered=self.recovered)
        if self.steps_done is None:
            return summary
        return replace(summary, steps_done=self.steps_done, steps_done_from="bag")


def settle_bag(bag: Path, scenario: Scenario, options: RunOptions) -> SettledBag:
    """After the run: recover a bag its recorder did not close, and take the true count of
    complete steps from the bag (the plant's progress lines lag, and stop if it is killed)."""
    mode = options.mode
    steps = [namespaced(options.namespace, topic) for topic, _ in step_topics(scenario)]
    recovered, note = None, None
    if files := recovery.unclosed_files(bag):
        megabytes = sum(f.stat().st_size for f in files) / 2**20
        print(
            f"note: the recorder did not close the bag; recovering {megabytes:.0f} MB of it "
            f"(Ctrl-C leaves it as it is, for `binform bag recover {bag}`)",
            file=sys.stderr,
            flush=True,
        )
        try:
            started = time.monotonic()
            result = recovery.recover(bag)
        except OSError as exc:
            return SettledBag(
                recovered=False,
                note=f"the recorder did not close the bag, and it cannot be rebuilt here "
                f"({exc.strerror}): free space, then run `binform bag recover {bag}`",
            )
        except KeyboardInterrupt:  # the partial copy is removed, the bag left as it was
            return SettledBag(
                recovered=False,
                note=f"recovery interrupted; the bag is as the recorder left it: "
                f"`binform bag recover {bag}` rebuilds it",
            )
        recovered = True
        note = (
            f"the recorder did not close the bag: {recovered_text(result)} (binform bag "
            f"recover, {time.monotonic() - started:.1f} s); steps "
            f"0..{result.complete_steps(steps) - 1} are complete in {bag}"
        )
    if mode == "realtime":  # topics at their own rates: the plant's count stands
        return SettledBag(recovered=recovered, note=note)
    try:
        counts = topic_counts(bag)
    except Exception:  # an unreadable bag: keep the plant's count
        return SettledBag(recovered=recovered, note=note)
    return SettledBag(min(counts.get(topic, 0) for topic in steps), recovered, note)


def analyzed(out: Path, tolerance: float, summary: RunSummary) -> dict[str, Any]:
    """The metrics of the finished run in ``out`` (metrics.json, figures, report.md written);
    the analysis, and with it matplotlib, is imported only for a run that is analysed."""
    from binform_sim.analysis.report import analyze_run  # noqa: PLC0415

    return analyze_run(out, tolerance, run_info=summary)


def unanalyzed(out: Path) -> int:
    """The end of a run asked not to be analysed (``--no-analysis``): where its bag is."""
    print(f"bag: {out / 'bag'}\nnot analysed (--no-analysis): run `binform analyze {out}`")
    return EXIT_OK


def finish_realtime(description: LaunchDescription, summary: RunSummary) -> int:
    """The end of a realtime run: its timing figures, then the analysis of its bag."""
    asked = (summary.rates or {}).get("real_time_factor")
    print(
        f"realtime: {summary.duration:g} s simulated in {number(summary.plant_wall_s, '.1f')} "
        f"s (r = {number(asked, 'g')} asked, "
        f"{number(summary.achieved_real_time_factor, '.3f')} achieved) after a start-up of "
        f"{number(summary.startup_s, '.1f')} s, on ROS_DOMAIN_ID {summary.domain_id}\n"
        + realtime_text(summary.realtime or {}),
        file=sys.stderr,
    )
    if not description.options.record:
        return EXIT_OK
    return analyse(description, summary, "resampled at the odometry rate: ")


def analyse(description: LaunchDescription, summary: RunSummary, how: str = "") -> int:
    """The analysis of the finished run's bag (unless --no-analysis), run.json again with its
    time, and the closing lines: where the bag, metrics and report are, the tail band."""
    out = description.options.out
    if not description.options.analyze:
        return unanalyzed(out)
    started = time.monotonic()
    try:
        metrics = analyzed(out, description.tolerance, summary)
    except OSError as exc:
        then = f"run `binform analyze {out}` (the bag is complete)"
        print(cannot_write(exc, out, then), file=sys.stderr)
        return EXIT_FAILED
    summary = replace(summary, analysis_s=time.monotonic() - started)
    if not save_summary(out, summary):
        return EXIT_FAILED
    fe = metrics["formation_error"]
    print(
        f"bag: {out / 'bag'}\nmetrics: {out}/metrics.json, report: {out}/report.md "
        f"({how}tail max |z~| = {fe['tail_max']:.4g}, "
        f"settles below {description.tolerance:g} at t = {seconds(fe['settling_time'])}; "
        f"analysis {number(summary.analysis_s, '.1f')} s)"
    )
    return EXIT_OK


def launch(description: LaunchDescription) -> int:
    """Run ``description`` to the end: the exit code of ``binform run`` (0, 1, 2, 130)."""
    options = description.options
    out = options.out
    problem = (
        placement_problem(description)
        or prefix_problem(description)
        or run_out_problem(out, description.overwrite)
        or domain_problem(options.domain_id)
        or namespace_problem(options.namespace)
        or view_problem(options.view_port)
        or static_peers_problem(options.static_peers)
        or pace_problem(options, description.scenario.dt)
        or capacity_problem(description)
    )
    if problem is not None:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_INVALID
    try:
        return started(description)
    finally:  # the room run.json was kept (taken once DIR is written)
        files.release(out / RESERVE)


def reserve_bytes(description: LaunchDescription) -> int:
    """Disk space for run.json, well above what it takes (paper run A's, 8 nodes in one
    container: 1.1 KiB)."""
    return 64 * 1024 + 1024 * len(description.nodes)


def started(description: LaunchDescription) -> int:
    """The run from its domain on: DIR written, the nodes run, the bag, run.json, analysis."""
    scenario, options = description.scenario, description.options
    out = options.out
    # until the launcher takes it, SIGTERM stops the command as Ctrl-C does
    previous_term = signal.signal(signal.SIGTERM, signal.default_int_handler)
    fresh, writing, launcher = not out.exists(), False, None
    try:
        with claimed_domain(options.domain_id, options.namespace) as domain:
            explicit = options.domain_id is not None and not reserved_for_us(
                domain, options.namespace
            )
            problem = domain_users(domain, options, scenario) if explicit else None
            if problem is not None:
                print(f"error: {problem}", file=sys.stderr)
                return EXIT_INVALID
            writing = True  # from here on, DIR's run files are this run's
            prepare_out(out, description.scenario_text)
            files.reserve(out / RESERVE, reserve_bytes(description))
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
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM before the launcher took them: no node runs
        if launcher is not None and any(n.process for n in launcher.nodes + launcher.extras):
            print(f"interrupted; what the run wrote is in {out}", file=sys.stderr)
            return EXIT_INTERRUPTED
        if writing:
            unwrite(out, fresh)
        print("interrupted during start-up, before any node was started", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:  # writing DIR's files, starting a process
        print(cannot_write(exc, out, "run again"), file=sys.stderr)
        return EXIT_FAILED
    finally:
        signal.signal(signal.SIGTERM, previous_term)
    return finish(description, launcher, summary)


def unwrite(out: Path, fresh: bool) -> None:
    """After a stop before any node started: the files this run wrote into ``out`` (an
    earlier run's were removed before, by --overwrite), and ``out`` itself if it made it."""
    clear(out, [out / name for name in (*RUN_FILES, LAYOUT_FILE, RESERVE)])
    if fresh:
        with contextlib.suppress(OSError):  # not empty: what else is there is not ours
            out.rmdir()


def report_unwritable(summary: RunSummary, settled: SettledBag, out: Path) -> int:
    """A recorder that could not write the bag (a full disk): one line naming the bag and
    the way back, whether run.json is written, and the processes that stopped with it."""
    bad = summary.unwritable or {}
    exc = OSError(bad.get("errno"), bad.get("error"), bad.get("file"))
    bag = bad.get("file", out / "bag")
    if settled.recovered:  # there was room again: the launcher rebuilt it
        then = f"run again ({settled.note})"
    else:
        then = f"run `binform bag recover {bag}` (it holds the steps recorded before)"
    print(
        cannot_write(exc, bag, then, kind="the bag "),
        file=sys.stderr,
    )
    unsaved = unsaved_summary(out, summary)
    print(unsaved or f"run.json is written: {out / 'run.json'}", file=sys.stderr)
    if summary.failed:
        print(
            f"the run stopped with it: {', '.join(summary.failed)}; logs in {out}/logs",
            file=sys.stderr,
        )
    return EXIT_FAILED


def finish(description: LaunchDescription, launcher: Launcher, summary: RunSummary) -> int:
    """After the nodes: the bag made sure of, run.json, what happened, the analysis."""
    scenario, options = description.scenario, description.options
    out, bag = options.out, options.out / "bag"
    if summary.failed and launcher.unwritable is None:  # the cause at once: recovering a
        report_failures(launcher, summary, out)  # large bag takes a while
    settled = settle_bag(bag, scenario, options) if options.record else SettledBag()
    summary = replace(settled.into(summary), unwritable=launcher.unwritable)
    files.release(out / RESERVE)  # the room kept for run.json
    if summary.unwritable is not None:  # the cause: the disk, then what it stopped
        return report_unwritable(summary, settled, out)
    unsaved = unsaved_summary(out, summary)
    if settled.note is not None:
        print(f"note: {settled.note}", file=sys.stderr)
    if unsaved is not None:  # every other cause said first
        print(unsaved, file=sys.stderr)
    if summary.failed or unsaved is not None:
        return EXIT_FAILED
    if summary.interrupted:
        print(interrupted_text(summary, bag if options.record else None), file=sys.stderr)
        return EXIT_INTERRUPTED
    if options.mode == "realtime":
        return finish_realtime(description, summary)
    notes(summary, out)
    if not options.record:
        return EXIT_OK
    short = incomplete_topics(bag, scenario.steps + 1)
    if short:
        log = next((p for p, hosted in summary.placement.items() if RECORDER in hosted), RECORDER)
        print(f"error: the bag lacks steps: {short}; see {out}/logs/{log}.log", file=sys.stderr)
        return EXIT_FAILED
    return analyse(description, summary)
