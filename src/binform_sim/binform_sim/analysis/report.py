"""One run's report: metrics, the paper's figures and the paper's claims checked.

:func:`analyze_run` reads a run directory (``DIR/bag`` from ``binform run``, else
``DIR/trajectory.npz`` + ``DIR/scenario.yaml`` from ``binform reference``) and writes
``DIR/metrics.json``, ``DIR/figures/*.png`` and ``DIR/report.md``.

The claims (Sec. 6 captions of Figs. 1-9, Props. 1-3, Cor. 1-2, Sec. 5) are checked with
explicit thresholds, stated again in every report:

* formation converged: tail max |z~| < tolerance (absolute, metres);
* a signal that the paper proves tends to zero (xi, v^r_i - v*, theta~, xi~) "converged to its
  band" when its tail max is at most ``REL_CONVERGED`` of its peak over the run, and is
  "shrinking" (not yet settled at T) when at most ``REL_SHRINKING`` of it.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from binform_sim.metrics import compute_metrics
from binform_sim.reference import Trajectory
from binform_sim.scenario import Scenario, ScenarioError, load_scenario

REL_CONVERGED = 0.2   # tail max <= 20 % of the peak: converged to the sampling band
REL_SHRINKING = 0.5   # tail max <= 50 % of the peak: decaying, not settled at T
TAIL_FRACTION = 0.1   # the tail is the last 10 % of the samples (metrics.compute_metrics)

FIGURE_CAPTIONS = {
    "trajectories": "agents in the plane from their start markers, final formation drawn "
                    "(inset: final formation over the desired shape z*)",
    "switching": "x-component of z~_1, sign(z~_1) and u~_1 over the run; right: the last "
                 "second, switching between +1 and -1",
    "velocities": "estimated reference velocities v^r_i of every agent against v* (x, y)",
    "disturbance": "w^d, theta~ = theta - w^d, (xi~ = xi - xi^), xi, (eta~ = eta - w^v) and "
                   "z~, x components",
    "formation_error": "max_k |z~_k(t)| on a log scale with the tolerance line",
}


class AnalysisError(RuntimeError):
    """The directory holds no analysable run; the message says what is missing."""


@dataclass
class LoadedRun:
    """A run read back from its directory."""

    run_dir: Path
    source: str                                 # "bag" | "reference"
    scenario: Scenario
    trajectory: Trajectory
    topics: dict[str, dict[str, Any]] | None    # bag runs: topic -> type, messages, bytes
    run_info: dict[str, Any] | None


# ----------------------------------------------------------------------------- loading

def _topic_stats(raw: dict[str, list[bytes]], bag: Path) -> dict[str, dict[str, Any]]:
    """Messages and serialized bytes per recorded topic (types from the bag's connections)."""
    from rosbags.rosbag2 import Reader  # noqa: PLC0415

    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
    return {topic: {"type": types.get(topic, "?"), "messages": len(msgs),
                    "bytes": int(getattr(msgs, "nbytes", None) or sum(map(len, msgs)))}
            for topic, msgs in sorted(raw.items())}


def _run_info(run_dir: Path) -> dict[str, Any] | None:
    """DIR/run.json (``binform run``), else the "run" block of an earlier DIR/metrics.json."""
    for name, key in (("run.json", None), ("metrics.json", "run")):
        path = run_dir / name
        if path.is_file():
            try:
                data = json.loads(path.read_text())
            except json.JSONDecodeError:
                continue
            info = data if key is None else data.get(key)
            if isinstance(info, dict):
                return info
    return None


def load_run(run_dir: Path) -> LoadedRun:
    """Scenario and trajectory of a run directory: from DIR/bag if there is one (the bag
    alone), else from DIR/trajectory.npz and DIR/scenario.yaml."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise AnalysisError(f"{run_dir} is not a directory")
    bag = run_dir / "bag"
    if bag.exists():
        from binform_sim.bag_reader import BagError, read_raw, trajectory_from_raw  # noqa: PLC0415

        try:
            raw = read_raw(bag)
            scenario, traj = trajectory_from_raw(raw, bag)
        except (BagError, ScenarioError) as exc:
            raise AnalysisError(str(exc)) from exc
        return LoadedRun(run_dir, "bag", scenario, traj, _topic_stats(raw, bag),
                         _run_info(run_dir))
    npz, yaml_path = run_dir / "trajectory.npz", run_dir / "scenario.yaml"
    if not npz.is_file():
        raise AnalysisError(f"{run_dir} has neither bag/ (a `binform run` recording) nor "
                            f"trajectory.npz (a `binform reference` run)")
    if not yaml_path.is_file():
        raise AnalysisError(f"{run_dir} has trajectory.npz but no scenario.yaml: copy the "
                            f"scenario file that made it to {yaml_path}")
    try:
        scenario = load_scenario(yaml_path)
    except ScenarioError as exc:
        raise AnalysisError(str(exc)) from exc
    return LoadedRun(run_dir, "reference", scenario, Trajectory.load(npz), None,
                     _run_info(run_dir))


# ----------------------------------------------------------------------------- claims

def _relative_claim(claim: str, paper: str, summary: dict[str, float] | None,
                    symbol: str) -> dict[str, Any]:
    """A signal the paper proves tends to 0: compare its tail max with its peak."""
    criterion = (f"tail max {symbol} <= {REL_CONVERGED:g} x peak (converged); "
                 f"<= {REL_SHRINKING:g} x peak (shrinking)")
    if summary is None:
        return {"claim": claim, "paper": paper, "criterion": criterion,
                "measured": "signal not present", "verdict": "n/a", "met": None}
    peak, tail = summary["peak"], summary["tail_max"]
    ratio = tail / peak if peak > 0 else 0.0
    if ratio <= REL_CONVERGED:
        verdict, met = "met", True
    elif ratio <= REL_SHRINKING:
        verdict, met = "shrinking, not settled at T", False
    else:
        verdict, met = "not met", False
    return {"claim": claim, "paper": paper, "criterion": criterion,
            "measured": f"tail max {tail:.4g}, peak {peak:.4g} (ratio {ratio:.3f})",
            "ratio": ratio, "verdict": verdict, "met": met}


def paper_claims(scenario: Scenario, metrics: dict[str, Any]) -> list[dict[str, Any]]:
    """What the paper claims for this kind of run, each with the numbers and a verdict."""
    from binform_sim.analysis.figures import run_kind  # noqa: PLC0415

    kind = run_kind(scenario)
    covered = kind.key != "other"
    fe = metrics["formation_error"]
    tol = metrics["tolerance"]
    where = kind.result if covered else "no result covers this run (measured only)"
    claims = [{
        "claim": "formation reached (z~ -> 0)", "paper": where,
        "criterion": f"tail max |z~| < tolerance {tol:g} m",
        "measured": f"tail max {fe['tail_max']:.4g} m (from {fe['initial']:.4g} m); stays "
                    f"below {tol:g} m from t = {_secs(fe['settling_time'])}",
        "verdict": "met" if fe["tail_max"] < tol else "not met",
        "met": bool(fe["tail_max"] < tol)}]
    if scenario.known_to == "all":
        claims.append({"claim": "reference velocities tracked (v^r_i = v*)", "paper": where,
                       "criterion": "v* known to every agent",
                       "measured": "v^r_i = v* by construction", "verdict": "met (trivially)",
                       "met": True})
    else:
        claims.append(_relative_claim("reference velocities tracked (v^r_i -> v*, eta~ -> 0)",
                                      where, metrics["reference_velocity_error"],
                                      "max_i |v^r_i - v*|"))
    claims.append(_relative_claim("velocity error xi -> 0 (agents move with v*)", where,
                                  metrics["xi"], "max_i |xi_i|"))
    if kind.key in ("case_i", "observer"):
        paper = "Cor. 1 (Case I)" if kind.key == "case_i" else "Sec. 5"
        claim = _relative_claim("disturbance rejected (theta~ -> 0)", paper,
                                metrics["theta_error"], "max_i |theta~_i|")
        d = metrics["disturbance_error"]
        if d is not None:
            claim["measured"] += (f"; d~ = d^ - d: tail max {d['tail_max']:.4g}, peak "
                                  f"{d['peak']:.4g}")
        claims.append(claim)
        if kind.key == "observer":
            claims.append(_relative_claim("observer error xi~ = xi - xi^ -> 0", "Sec. 5",
                                          metrics["xi_error"], "max_i |xi~_i|"))
    elif kind.key == "case_ii":
        th = metrics["theta_error"]
        claims.append({"claim": "theta~ -> 0", "paper": "Cor. 2 (Case II)",
                       "criterion": "not claimed: Cor. 2 proves z~ -> 0 and xi -> 0 only",
                       "measured": f"tail max {th['tail_max']:.4g}, peak {th['peak']:.4g}"
                       if th else "signal not present",
                       "verdict": "not claimed", "met": None})
    elif any(d is not None for d in scenario.disturbances):
        th = metrics["theta_error"]
        claims.append({"claim": "disturbance rejected", "paper": "none",
                       "criterion": "no result of the paper covers this combination",
                       "measured": f"tail max |theta~| {th['tail_max']:.4g}" if th
                       else "no disturbance model", "verdict": "not claimed", "met": None})
    return claims


# ----------------------------------------------------------------------------- report

def _fmt(value: Any, digits: int = 4) -> str:
    if value is None:
        return "never"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _secs(value: float | None) -> str:
    return "never" if value is None else f"{value:.4g} s"


def _scenario_block(s: Scenario) -> dict[str, Any]:
    from binform_sim.analysis.figures import run_kind  # noqa: PLC0415

    kind = run_kind(s)
    return {"name": s.name, "description": s.description, "n": s.n, "p": s.p, "m": s.m,
            "known_to": s.known_to, "leader": s.leader, "variant": s.variant, "dt": s.dt,
            "duration": s.duration, "steps": s.steps, "kind": kind.key,
            "result": kind.result, "paper_run": kind.paper_run,
            "disturbed_agents": [i + 1 for i, d in enumerate(s.disturbances) if d]}


SIGNALS = [("velocity_tracking_error", "max_i |xi_i + v^r_i - v*| (m/s)"),
           ("reference_velocity_error", "max_i |v^r_i - v*| (m/s)"),
           ("xi", "max_i |xi_i| (m/s)"),
           ("eta_error", "max_i |eta_i - w^v| (followers)"),
           ("theta_error", "max_i |theta_i - w^d_i|"),
           ("disturbance_error", "max_i |d^_i - d_i|"),
           ("xi_error", "max_i |xi_i - xi^_i| (m/s)")]


def _disturbance_caption(s: dict[str, Any]) -> str:
    """The disturbance figure's panels for this run, in the paper's caption order."""
    panels = ["w^d", "theta~ = theta - w^d"]
    if s["variant"] == "observer":
        panels.append("xi~ = xi - xi^")
    panels.append("xi")
    if s["known_to"] == "leader":
        panels.append("eta~ = eta - w^v (followers)")
    return ", ".join(panels) + " and z~, x components, over time"


def render_report(metrics: dict[str, Any], figures: dict[str, str]) -> str:
    """report.md from the metrics dict written by :func:`analyze_run`."""
    s, fe, run = metrics["scenario"], metrics["formation_error"], metrics.get("run") or {}
    who = f"agent {s['leader']} (leader)" if s["known_to"] == "leader" else "every agent"
    lines = [f"# Run report: {s['name']}", "", "## What ran", "",
             s["description"] or "(no description)", "",
             "| | |", "| --- | --- |",
             f"| source | {metrics['source']} ({'DIR/bag, read back from the bag alone' if metrics['source'] == 'bag' else 'DIR/trajectory.npz'}) |",
             f"| agents N, dimension p, edges M | {s['n']}, {s['p']}, {s['m']} |",
             f"| v* known to | {who} |",
             f"| controller variant | {s['variant']} |",
             f"| disturbed agents | {', '.join(map(str, s['disturbed_agents'])) or 'none'} |",
             f"| paper result | {s['result']}"
             + (f"; Sec. 6 run {s['paper_run']}" if s["paper_run"] else "") + " |",
             f"| dt, T, steps | {s['dt']:g} s, {s['duration']:g} s, {s['steps']} |"]
    if run.get("wall_time_s") is not None:
        lines.append(f"| wall time | {run['wall_time_s']:.1f} s ({run.get('kind', '?')} run) |")
    if run.get("steps_per_s") is not None:
        lines.append(f"| steps/s | {run['steps_per_s']:.0f} |")
    tail = f"last {metrics['tail_fraction']:.0%} of the samples, t >= {metrics['tail_start']:g} s"
    lines += ["", "## Metrics", "", f"Norms are Euclidean per agent or edge; tail = {tail}.",
              "", "| formation error max_k \\|z~_k\\| | value |", "| --- | --- |",
              f"| initial | {_fmt(fe['initial'])} m |",
              f"| tail max | {_fmt(fe['tail_max'])} m |",
              f"| tail rms | {_fmt(fe['tail_rms'])} m |",
              f"| first below {metrics['tolerance']:g} m | {_secs(fe['time_to_tolerance'])} |",
              f"| stays below {metrics['tolerance']:g} m from | {_secs(fe['settling_time'])} |",
              f"| per-edge tail max (m) | {', '.join(_fmt(v, 3) for v in fe['per_edge_tail_max'])} |",
              "", "| signal | peak | tail max | final |", "| --- | --- | --- | --- |"]
    for key, label in SIGNALS:
        v = metrics.get(key)
        if key == "theta_error" and not s["disturbed_agents"]:
            v = None  # compute_metrics reports 0 for an empty theta (no disturbance model)
        if v is not None:
            lines.append(f"| {label.replace('|', chr(92) + '|')} | {_fmt(v['peak'])} | "
                         f"{_fmt(v['tail_max'])} | {_fmt(v['final'])} |")
    sw = metrics["sign_switches"]["tail_per_edge_per_second"]
    lines += ["", f"Sign switches in the tail, per edge per second: "
              f"{', '.join(f'{v:.0f}' for v in sw)}.", "", "## Paper claims", "",
              "| claim | paper | criterion | measured | verdict |",
              "| --- | --- | --- | --- | --- |"]
    for c in metrics["claims"]:
        cells = [c["claim"], c["paper"], c["criterion"], c["measured"], f"**{c['verdict']}**"]
        lines.append("| " + " | ".join(x.replace("|", "\\|") for x in cells) + " |")
    th = metrics["thresholds"]
    lines += ["", "Thresholds: formation converged when the tail max of max_k |z~_k| is below "
              f"the tolerance {metrics['tolerance']:g} m; a signal the paper proves tends to 0 "
              f"converged to its band when its tail max is at most {th['rel_converged']:g} of "
              f"its peak, and is shrinking (not settled at T) when at most "
              f"{th['rel_shrinking']:g}. A sampled loop holds each sign for dt, so errors "
              "settle in a band that shrinks with dt instead of reaching 0.", "",
              "## Figures", ""]
    paper_figs = metrics.get("paper_figures", {})
    for name, rel in figures.items():
        ref = f"paper {paper_figs[name]}" if name in paper_figs else "not a paper figure " \
            "for this run"
        caption = _disturbance_caption(s) if name == "disturbance" else FIGURE_CAPTIONS[name]
        lines += [f"### {name} ({ref})", "", caption + ".", "",
                  f"![{name}]({rel})", ""]
    topics = metrics.get("bag_topics")
    if topics:
        total_m = sum(v["messages"] for v in topics.values())
        total_b = sum(v["bytes"] for v in topics.values())
        lines += ["## Bag", "", "| topic | type | messages | bytes |",
                  "| --- | --- | --- | --- |"]
        lines += [f"| {t} | {v['type']} | {v['messages']} | {v['bytes']} |"
                  for t, v in topics.items()]
        lines += [f"| total | | {total_m} | {total_b} |", ""]
    return "\n".join(lines).rstrip() + "\n"


def analyze_run(run_dir: Path, tolerance: float = 0.05, *,
                run_info: dict[str, Any] | None = None) -> dict[str, Any]:
    """Analyse one run directory; writes metrics.json, figures/*.png and report.md there and
    returns the metrics dict. ``run_info`` (wall time, ...) overrides DIR/run.json."""
    from binform_sim.analysis.figures import run_kind, write_figures  # noqa: PLC0415

    loaded = load_run(run_dir)
    run_dir, s = loaded.run_dir, loaded.scenario
    metrics = compute_metrics(loaded.trajectory, tolerance=tolerance,
                              tail_fraction=TAIL_FRACTION)
    metrics["run"] = run_info if run_info is not None else loaded.run_info
    metrics["source"] = loaded.source
    metrics["scenario"] = _scenario_block(s)
    metrics["thresholds"] = {"tolerance": tolerance, "rel_converged": REL_CONVERGED,
                             "rel_shrinking": REL_SHRINKING}
    metrics["claims"] = paper_claims(s, metrics)
    metrics["paper_figures"] = run_kind(s).paper_figures
    if loaded.topics is not None:
        metrics["bag_topics"] = loaded.topics
    fig_dir = run_dir / "figures"
    for stale in FIGURE_CAPTIONS:  # from an earlier analysis of another kind of run
        (fig_dir / f"{stale}.png").unlink(missing_ok=True)
    paths = write_figures(loaded.trajectory, s, fig_dir, tolerance=tolerance)
    figures = {name: os.path.relpath(p, run_dir) for name, p in paths.items()}
    metrics["figures"] = figures
    (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    (run_dir / "report.md").write_text(render_report(metrics, figures))
    return metrics


def claims_met(metrics: dict[str, Any]) -> bool:
    """True when every claim the paper makes for this run was met (n/a ones ignored)."""
    return all(c["met"] is not False for c in metrics["claims"])


__all__ = ["AnalysisError", "LoadedRun", "analyze_run", "claims_met", "load_run",
           "paper_claims", "render_report"]
