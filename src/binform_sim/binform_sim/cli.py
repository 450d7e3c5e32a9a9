"""The ``binform`` command line: one entry point, one subcommand per job.

Exit codes: 0 success, 1 a run failed, 2 invalid input (scenario or arguments), 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from binform_sim import bag_tools, inspect_cli
from binform_sim.analysis import cli as analysis_cli
from binform_sim.scenario import Scenario, ScenarioError, load_scenario

EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130


def _load(path: str) -> Scenario:
    """Load a scenario or exit 2 with every problem listed on stderr."""
    try:
        return load_scenario(path)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_INVALID) from None


def _seconds(value: float | None) -> str:
    return "never" if value is None else f"{value:.3f} s"


def _describe(s: Scenario) -> str:
    leader = f"leader {s.leader}" if s.known_to == "leader" else "all agents"
    return (f"{s.name}: N={s.n} agents in R^{s.p}, M={s.m} edges, v* known to {leader}, "
            f"controller {s.variant}, dt={s.dt:g} s, T={s.duration:g} s ({s.steps} steps)")


def cmd_validate(args: argparse.Namespace) -> int:
    for path in args.scenario:
        print(f"ok: {path}: {_describe(_load(path))}")
    return EXIT_OK


def cmd_reference(args: argparse.Namespace) -> int:
    from binform_sim.progress import Progress  # noqa: PLC0415
    from binform_sim.reference import run_reference  # noqa: PLC0415

    scenario = _load(args.scenario)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(_describe(scenario), file=sys.stderr)
    started = time.perf_counter()
    with Progress(scenario.steps, scenario.dt, quiet=args.quiet) as bar:
        trajectory = run_reference(scenario, progress=bar.update)
    wall = time.perf_counter() - started
    trajectory.save(out / "trajectory.npz")
    (out / "scenario.yaml").write_text(Path(args.scenario).read_text())
    from binform_sim.analysis.report import analyze_run  # noqa: PLC0415 - matplotlib

    metrics = analyze_run(out, args.tolerance, run_info={
        "kind": "reference", "scenario": scenario.name, "dt": scenario.dt,
        "duration": scenario.duration, "steps": scenario.steps, "wall_time_s": wall,
        "steps_per_s": scenario.steps / wall})
    fe = metrics["formation_error"]
    print(f"wrote {out}/trajectory.npz, {out}/metrics.json, {out}/report.md: tail max |z~| = "
          f"{fe['tail_max']:.4g}, settles below {args.tolerance:g} at t = "
          f"{_seconds(fe['settling_time'])} ({scenario.steps / wall:.0f} steps/s)")
    return EXIT_OK


def _incomplete_topics(bag: Path, steps: int) -> dict[str, int]:
    """Topics of a finished run's bag that hold fewer than ``steps`` messages."""
    from rosbags.rosbag2 import Reader  # noqa: PLC0415

    with Reader(bag) as reader:
        return {c.topic: c.msgcount for c in reader.connections
                if c.msgcount < (1 if c.topic == "/binform/scenario" else steps)}


def cmd_run(args: argparse.Namespace) -> int:
    import shutil  # noqa: PLC0415

    from binform_sim.launcher import Launcher, RunOptions, claimed_domain  # noqa: PLC0415
    from binform_sim.progress import Progress  # noqa: PLC0415

    scenario = _load(args.scenario)
    out = Path(args.out)
    bag = out / "bag"
    if bag.exists():
        if not args.overwrite:
            print(f"error: {bag} exists; choose another --out or pass --overwrite",
                  file=sys.stderr)
            return EXIT_INVALID
        shutil.rmtree(bag)
    out.mkdir(parents=True, exist_ok=True)
    text = Path(args.scenario).read_text()
    (out / "scenario.yaml").write_text(text)
    options = RunOptions(out=out, record=not args.no_record, timeout_s=args.timeout,
                         startup_timeout_s=args.startup_timeout,
                         domain_id=args.domain_id, localhost_only=not args.subnet,
                         transport=args.transport, quiet=args.quiet)
    print(_describe(scenario), file=sys.stderr)
    try:
        with claimed_domain(args.domain_id) as domain, \
                Progress(scenario.steps + 1, scenario.dt, quiet=args.quiet) as bar:
            launcher = Launcher(scenario, text, options, on_progress=bar.update)
            summary = launcher.run(domain)
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    steps = scenario.steps + 1
    plant_wall = summary["plant_wall_s"]
    summary.update({"kind": "distributed", "scenario": scenario.name, "dt": scenario.dt,
                    "duration": scenario.duration, "steps": scenario.steps,
                    "steps_per_s": steps / plant_wall if plant_wall else None})
    (out / "run.json").write_text(json.dumps(summary, indent=2) + "\n")
    if summary["failed"]:
        for name in summary["failed"]:
            tail = "\n    ".join(launcher.tail(name)[-8:])
            print(f"error: node {name} failed (exit {summary['exit_codes'][name]}); "
                  f"last lines of {out}/logs/{name}.log:\n    {tail}", file=sys.stderr)
        return EXIT_FAILED
    if summary["interrupted"]:
        print(f"interrupted after {summary['steps_done']} of {steps} steps; "
              f"the bag in {bag} is closed and readable", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"{steps} steps in {plant_wall:.1f} s ({summary['steps_per_s']:.0f} steps/s) on "
          f"ROS_DOMAIN_ID {summary['domain_id']}", file=sys.stderr)
    stalls = summary["stalls_s"]
    if stalls:
        longest, name = max((max(v), k) for k, v in stalls.items())
        print(f"note: {sum(map(len, stalls.values()))} wait(s) over 1 s during the run "
              f"(longest {longest:.1f} s, {name}); see 'stall:' in {out}/logs", file=sys.stderr)
    if args.no_record:
        return EXIT_OK
    short = _incomplete_topics(bag, scenario.steps + 1)
    if short:
        print(f"error: the bag lacks steps: {short}; see {out}/logs/recorder.log",
              file=sys.stderr)
        return EXIT_FAILED
    from binform_sim.analysis.report import analyze_run  # noqa: PLC0415 - matplotlib

    metrics = analyze_run(out, args.tolerance, run_info=summary)
    fe = metrics["formation_error"]
    print(f"bag: {bag}\nmetrics: {out}/metrics.json, report: {out}/report.md "
          f"(tail max |z~| = {fe['tail_max']:.4g}, "
          f"settles below {args.tolerance:g} at t = {_seconds(fe['settling_time'])})")
    return EXIT_OK


def cmd_shm_clean(args: argparse.Namespace) -> int:
    from binform_sim.launcher import remove_stale_segments, stale_segments  # noqa: PLC0415

    stale = stale_segments() if args.dry_run else remove_stale_segments()
    verb = "would remove" if args.dry_run else "removed"
    if stale:
        print(f"{verb} {len(stale)} stale Fast DDS file(s) from /dev/shm: " + ", ".join(stale))
    else:
        print("no stale Fast DDS files in /dev/shm")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="binform", description="Formation control with "
                                     "binary information (Jafarian & De Persis): validate, "
                                     "run, record and analyse.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("validate", help="check scenario files without running anything")
    p.add_argument("scenario", nargs="+", help="scenario YAML file(s)")
    p.set_defaults(func=cmd_validate)
    p = sub.add_parser("reference", help="centralized ROS-free reference run")
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--tolerance", type=float, default=0.05,
                   help="formation error tolerance for time-to-tolerance (default 0.05)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_reference)
    p = sub.add_parser("run", help="distributed run: one process per node, recorded to MCAP")
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--out", required=True, help="output directory (bag, params, logs, metrics)")
    p.add_argument("--domain-id", type=int, default=None,
                   help="ROS_DOMAIN_ID (default: a free one in 1..101, locked for the run)")
    p.add_argument("--timeout", type=float, default=30.0,
                   help="seconds a node may wait for a peer before the run fails (default 30)")
    p.add_argument("--startup-timeout", type=float, default=60.0,
                   help="seconds the nodes may take to discover each other (default 60)")
    p.add_argument("--transport", choices=["udp", "shm"], default="udp",
                   help="Fast DDS builtin transports: udp (default; with localhost-only "
                        "discovery rmw_fastrtps still adds shared memory) or shm")
    p.add_argument("--subnet", action="store_true",
                   help="discover peers on the subnet (default: localhost only)")
    p.add_argument("--no-record", action="store_true", help="run without the recorder")
    p.add_argument("--overwrite", action="store_true", help="replace an existing DIR/bag")
    p.add_argument("--tolerance", type=float, default=0.05,
                   help="formation error tolerance for time-to-tolerance (default 0.05)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("shm", help="Fast DDS shared-memory files (like fastdds shm)")
    ssub = p.add_subparsers(dest="shm_command", required=True, metavar="SUBCOMMAND")
    p = ssub.add_parser("clean", help="remove the /dev/shm files of Fast DDS participants that "
                        "no longer exist (no live process maps or holds them)")
    p.add_argument("--dry-run", action="store_true", help="only list what would be removed")
    p.set_defaults(func=cmd_shm_clean)
    inspect_cli.register(sub)
    bag_tools.register(sub)
    analysis_cli.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
