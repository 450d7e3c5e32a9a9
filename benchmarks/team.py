"""Benchmark: the reference engine by team size, beside the per-agent loop it replaced.

For N = 5 (the paper's run A) and generated teams (`scenario generate --dim 2 --graph random
--seed 7`: leader-only, plain controller) of N = 100, 1,000 and 10,000 agents it runs, each
in a fresh process, this tree's reference engine and the per-agent loop of the commit before
the engine (its `src/` taken with `git archive`, so nothing is checked out): set-up time,
steps/s of the loop, us per agent-step, peak RSS, and (this tree, up to --analysis-max
agents) the time of the analysis `binform reference` runs after the loop (metrics, figures,
report). Prints a table; --json writes every figure.

    .venv/bin/python benchmarks/team.py [--agents 5 100 1000 10000] [--old REV] [--json F]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
ENGINE = "src/binform_sim/binform_sim/run/engine.py"
STEPS = {5: 3000, 100: 1000, 1000: 500, 10000: 200}  # loop steps per case (dt = 1 ms)
OLD_STEPS = {5: 3000, 100: 500, 1000: 50, 10000: 5}
OLD_MAX_AGENTS = 1000  # the old set-up is quadratic: a dense incidence matrix per agent


def scenario_doc(n: int, steps: int) -> dict:
    if n == 5:
        doc = yaml.safe_load((ROOT / "config/paper/a_leader_only.yaml").read_text())
    else:
        from binform_sim.scenario.generate import GeneratorOptions, generate

        doc = generate(GeneratorOptions(agents=n, dim=2, graph="random", seed=7))
    doc["time"] = {**doc.get("time", {}), "dt": 1e-3, "duration": steps * 1e-3}
    return doc


def worker(kind: str, doc_path: Path, analysis: bool) -> dict:
    """One case in this process: the engine (kind "new") or the old loop ("old")."""
    from binform_sim.run.reference import run_reference
    from binform_sim.scenario import parse_scenario

    doc = yaml.safe_load(doc_path.read_text())
    started = time.perf_counter()
    s = parse_scenario(doc)
    parsed = time.perf_counter() - started
    if kind == "new":
        from binform_sim.run.engine import Engine

        t0 = time.perf_counter()
        Engine(s)  # the set-up alone
        setup = time.perf_counter() - t0
        t0 = time.perf_counter()
        traj = run_reference(s)
        loop = time.perf_counter() - t0 - setup
    else:  # set-up: a run of one step; the loop: the rest of a full run
        one = parse_scenario({**doc, "time": {**doc["time"], "duration": doc["time"]["dt"]}})
        t0 = time.perf_counter()
        run_reference(one)
        setup = time.perf_counter() - t0
        t0 = time.perf_counter()
        traj = run_reference(s)
        loop = time.perf_counter() - t0 - setup
    out: dict = {
        "parse_s": parsed,
        "setup_s": setup,
        "steps": s.steps,
        "steps_per_s": s.steps / loop,
        "us_per_agent_step": loop / s.steps / s.n * 1e6,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }
    if analysis:
        from binform_sim.analysis.report import analyze_run

        with tempfile.TemporaryDirectory() as tmp:
            traj.save(Path(tmp) / "trajectory.npz")
            (Path(tmp) / "scenario.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))
            t0 = time.perf_counter()
            analyze_run(Path(tmp), 0.05)
            out["analysis_s"] = time.perf_counter() - t0
    return out


def old_tree(rev: str | None, into: Path) -> tuple[str, Path]:
    """The src/ of the commit before the engine (or ``rev``), extracted into ``into``."""
    if rev is None:
        added = subprocess.run(
            ["git", "-C", str(ROOT), "log", "--diff-filter=A", "--format=%H", "--", ENGINE],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split()
        rev = f"{added[-1]}^" if added else "HEAD"
    sha = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--short", rev],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", sha, "src"], capture_output=True, check=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return sha, into / "src"


def run_case(kind: str, doc_path: Path, src: Path | None, analysis: bool) -> dict:
    env = dict(os.environ)
    if src is not None:  # the old tree's packages before this tree's editable installs
        paths = [
            str(src / pkg)
            for pkg in ("binform_common", "binform_agent", "binform_sensor", "binform_sim")
        ]
        env["PYTHONPATH"] = os.pathsep.join(paths + [env.get("PYTHONPATH", "")])
    argv = [sys.executable, __file__, "--worker", kind, str(doc_path)]
    if analysis:
        argv.append("--with-analysis")
    done = subprocess.run(argv, capture_output=True, text=True, env=env, cwd="/tmp")
    if done.returncode:
        return {"error": done.stderr.strip().splitlines()[-1:]}
    result: dict = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, nargs="+", default=[5, 100, 1000, 10000])
    ap.add_argument("--old", help="the revision of the old loop (default: before the engine)")
    ap.add_argument("--analysis-max", type=int, default=1000)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    ap.add_argument("--with-analysis", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(worker(args.worker[0], Path(args.worker[1]), args.with_analysis)))
        return 0
    print(f"load average at start: {os.getloadavg()}", flush=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        sha, src = old_tree(args.old, Path(tmp))
        print(f"old loop: {sha}", flush=True)
        print(
            f"{'N':>6} {'engine':>7} {'steps':>6} {'steps/s':>9} {'us/agent-step':>14} "
            f"{'set-up s':>9} {'peak RSS MB':>12} {'analysis s':>11} {'load':>5}",
            flush=True,
        )
        for n in args.agents:
            for kind in ("new", "old"):
                if kind == "old" and n > OLD_MAX_AGENTS:
                    continue
                steps = (STEPS if kind == "new" else OLD_STEPS)[n]
                doc_path = Path(tmp) / f"n{n}_{steps}.yaml"
                doc_path.write_text(yaml.safe_dump(scenario_doc(n, steps), sort_keys=False))
                analysis = kind == "new" and n <= args.analysis_max
                r = run_case(kind, doc_path, src if kind == "old" else None, analysis)
                r.update(
                    agents=n,
                    engine="engine" if kind == "new" else f"loop {sha}",
                    load=os.getloadavg()[0],
                )
                rows.append(r)
                if "error" in r:
                    print(f"{n:>6} {kind:>7} error: {r['error']}", flush=True)
                    continue
                a = f"{r['analysis_s']:.1f}" if "analysis_s" in r else "-"
                print(
                    f"{n:>6} {kind:>7} {r['steps']:>6} {r['steps_per_s']:>9.0f} "
                    f"{r['us_per_agent_step']:>14.3f} {r['setup_s']:>9.2f} "
                    f"{r['peak_rss_mb']:>12.0f} {a:>11} {r['load']:>5.2f}",
                    flush=True,
                )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
