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

from binform_sim.scenario import Scenario, ScenarioError, load_scenario

EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130


def _load(path: str) -> Scenario:
    """Load a scenario or exit 2 with every problem listed on stderr."""
    try:
        return load_scenario(path)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_INVALID) from None


def _describe(s: Scenario) -> str:
    leader = f"leader {s.leader}" if s.known_to == "leader" else "all agents"
    return (f"{s.name}: N={s.n} agents in R^{s.p}, M={s.m} edges, v* known to {leader}, "
            f"controller {s.variant}, dt={s.dt:g} s, T={s.duration:g} s ({s.steps} steps)")


def cmd_validate(args: argparse.Namespace) -> int:
    for path in args.scenario:
        print(f"ok: {path}: {_describe(_load(path))}")
    return EXIT_OK


def cmd_reference(args: argparse.Namespace) -> int:
    from binform_sim.metrics import compute_metrics  # noqa: PLC0415 - keep validate fast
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
    metrics = compute_metrics(trajectory, tolerance=args.tolerance)
    metrics["run"] = {"kind": "reference", "scenario": scenario.name, "dt": scenario.dt,
                      "duration": scenario.duration, "steps": scenario.steps,
                      "wall_time_s": wall, "steps_per_s": scenario.steps / wall}
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    (out / "scenario.yaml").write_text(Path(args.scenario).read_text())
    fe = metrics["formation_error"]
    print(f"wrote {out}/trajectory.npz, {out}/metrics.json: tail max |z~| = "
          f"{fe['tail_max']:.4g}, settles below {args.tolerance:g} at t = "
          f"{fe['settling_time']} s ({scenario.steps / wall:.0f} steps/s)")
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
