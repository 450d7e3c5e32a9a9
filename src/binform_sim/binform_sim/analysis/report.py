"""One run's report: metrics, the paper's figures and the paper's claims checked.

:func:`analyze_run` reads a run directory (``DIR/bag`` from ``binform run``, else
``DIR/trajectory.npz`` + ``DIR/scenario.yaml`` from ``binform reference``) and writes
``DIR/metrics.json``, ``DIR/figures/*.png`` and ``DIR/report.md``.

The claims are checked by :mod:`binform_sim.analysis.claims`, whose thresholds every report
states again.
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from binform_common import files
from binform_sim.analysis.bands import SAMPLE, large_team, spread
from binform_sim.analysis.claims import REL_CONVERGED, REL_SHRINKING, paper_claims, secs
from binform_sim.analysis.figures import unplottable, write_figures
from binform_sim.analysis.metrics import compute_metrics
from binform_sim.analysis.realtime import realtime_block
from binform_sim.analysis.runs import load_run
from binform_sim.run.summary import RunInfo, RunSummary
from binform_sim.scenario import Scenario
from binform_sim.scenario.paper_results import covering

SOURCES = {"bag": "DIR/bag, read back from the bag alone", "reference": "DIR/trajectory.npz"}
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
TEAM_CAPTIONS = {  # a large team's figures (binform_sim.analysis.bands.large_team)
    "trajectories": f"left: every agent's start and final position as points and {SAMPLE} "
    "sampled agents' paths; right: the final positions over the desired shape z*",
    "velocities": "the agents' reference velocities v^r_i against v* (x, y): min-max, 5-95 % "
    f"and median over the team, and {SAMPLE} sampled agents",
    "formation_error": "max_k |z~_k(t)| on a log scale with the tolerance line, over the "
    "per-edge |z~_k|: min-max, 5-95 % and median over the edges",
}


# ----------------------------------------------------------------------------- report


def _fmt(value: Any, digits: int = 4) -> str:
    if value is None:
        return "never"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _scenario_block(s: Scenario) -> dict[str, Any]:
    kind = covering(s)
    return {
        "name": s.name,
        "description": s.description,
        "n": s.n,
        "p": s.p,
        "m": s.m,
        "known_to": s.known_to,
        "leader": s.leader,
        "variant": s.variant,
        "dt": s.dt,
        "duration": s.duration,
        "steps": s.steps,
        "kind": kind.key,
        "result": kind.result,
        "paper_run": kind.paper_run,
        "disturbed_agents": [i + 1 for i, d in enumerate(s.disturbances) if d],
        "sensing": [e.describe() for e in s.sensing.edges] if s.sensing else None,
    }


SIGNALS = [
    ("velocity_tracking_error", "max_i |xi_i + v^r_i - v*| (m/s)"),
    ("reference_velocity_error", "max_i |v^r_i - v*| (m/s)"),
    ("xi", "max_i |xi_i| (m/s)"),
    ("eta_error", "max_i |eta_i - w^v| (followers)"),
    ("theta_error", "max_i |theta_i - w^d_i|"),
    ("disturbance_error", "max_i |d^_i - d_i|"),
    ("xi_error", "max_i |xi_i - xi^_i| (m/s)"),
]


def _disturbance_caption(s: dict[str, Any]) -> str:
    """The disturbance figure's panels for this run, in the paper's caption order."""
    panels = ["w^d", "theta~ = theta - w^d"]
    if s["variant"] == "observer":
        panels.append("xi~ = xi - xi^")
    panels.append("xi")
    if s["known_to"] == "leader":
        panels.append("eta~ = eta - w^v (followers)")
    text = ", ".join(panels) + " and z~, x components, over time"
    if large_team(s["n"], s["m"]):
        text += f" (each: min-max, 5-95 % and median over the team, and {SAMPLE} sampled)"
    return text


def _realtime_lines(block: dict[str, Any] | None) -> list[str]:
    """The report's realtime section (binform_sim.analysis.realtime), or nothing."""
    if not block:
        return []
    ages = block["mean_age_s"]

    def ms(value: float | None) -> str:
        return "?" if value is None else f"{value * 1e3:.1f} ms"

    lines = [
        "## Realtime timing",
        "",
        "Signals resampled onto the odometry period by zero-order hold. Mean age at use: "
        f"odometry at the sensor a_o = {ms(ages['odometry_at_sensor_s'])}, signs at the agents "
        f"a_s = {ms(ages['signs_at_agents_s'])}, commands at the plant "
        f"a_c = {ms(ages['commands_at_plant_s'])}; effective hold h_eff = T_c + 2 (a_o + a_s + "
        f"a_c) = {ms(block['effective_hold_s'])}; tail band / h_eff = "
        f"{_fmt(block['band_per_hold'])} 1/s (lockstep: 25-31 1/s).",
        "",
        "| node | ticks | overruns | lost ticks | stale uses | late | not ready |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, c in block["counts"].items():
        cells = [
            c.get(k) for k in ("ticks", "overruns", "lost_ticks", "stale", "late", "not_ready")
        ]
        lines.append(f"| {name} | " + " | ".join(_fmt(v) for v in cells) + " |")
    return [*lines, ""]


def render_report(metrics: dict[str, Any], figures: dict[str, str]) -> str:
    """report.md from the metrics dict written by :func:`analyze_run`: what ran, the metrics,
    the paper's claims, the realtime timing (a realtime run), the figures and the bag."""
    lines = [
        *_what_ran(metrics),
        *_metrics_lines(metrics),
        *_claims_lines(metrics),
        *_realtime_lines(metrics.get("realtime")),
        *_figure_lines(metrics, figures),
        *_bag_lines(metrics.get("bag_topics")),
    ]
    return "\n".join(lines).rstrip() + "\n"


def _what_ran(metrics: dict[str, Any]) -> list[str]:
    s, run = metrics["scenario"], metrics.get("run") or {}
    who = f"agent {s['leader']} (leader)" if s["known_to"] == "leader" else "every agent"
    lines = [
        f"# Run report: {s['name']}",
        "",
        "## What ran",
        "",
        s["description"] or "(no description)",
        "",
        "| | |",
        "| --- | --- |",
        f"| source | {metrics['source']} ({SOURCES[metrics['source']]}) |",
        f"| agents N, dimension p, edges M | {s['n']}, {s['p']}, {s['m']} |",
        f"| v* known to | {who} |",
        f"| controller variant | {s['variant']} |",
        f"| disturbed agents | {', '.join(map(str, s['disturbed_agents'])) or 'none'} |",
        f"| paper result | {s['result']}"
        + (f"; Sec. 6 run {s['paper_run']}" if s["paper_run"] else "")
        + " |",
        f"| dt, T, steps | {s['dt']:g} s, {s['duration']:g} s, {s['steps']} |",
    ]
    if s.get("sensing"):
        models = "; ".join(f"{k}: {d}" for k, d in enumerate(s["sensing"], start=1))
        lines.append(f"| sensing model per edge | {models} |")
    if run.get("wall_time_s") is not None:
        lines.append(f"| wall time | {run['wall_time_s']:.1f} s ({run.get('kind', '?')} run) |")
    if run.get("steps_per_s") is not None:
        lines.append(f"| steps/s | {run['steps_per_s']:.0f} |")
    return lines


def _metrics_lines(metrics: dict[str, Any]) -> list[str]:
    s, fe = metrics["scenario"], metrics["formation_error"]
    large = large_team(s["n"], s["m"])
    tail = f"last {metrics['tail_fraction']:.0%} of the samples, t >= {metrics['tail_start']:g} s"
    lines = [
        "",
        "## Metrics",
        "",
        f"Norms are Euclidean per agent or edge; tail = {tail}.",
        "",
        "| formation error max_k \\|z~_k\\| | value |",
        "| --- | --- |",
        f"| initial | {_fmt(fe['initial'])} m |",
        f"| tail max | {_fmt(fe['tail_max'])} m |",
        f"| tail rms | {_fmt(fe['tail_rms'])} m |",
        f"| first below {metrics['tolerance']:g} m | {secs(fe['time_to_tolerance'])} |",
        f"| stays below {metrics['tolerance']:g} m from | {secs(fe['settling_time'])} |",
        f"| per-edge tail max (m) | {_per_edge(fe['per_edge_tail_max'], large, 3)} |",
        "",
        "| signal | peak | tail max | final |",
        "| --- | --- | --- | --- |",
    ]
    for key, label in SIGNALS:
        v = metrics.get(key)
        if key == "theta_error" and not s["disturbed_agents"]:
            v = None  # compute_metrics reports 0 for an empty theta (no disturbance model)
        if v is not None:
            lines.append(
                f"| {label.replace('|', chr(92) + '|')} | {_fmt(v['peak'])} | "
                f"{_fmt(v['tail_max'])} | {_fmt(v['final'])} |"
            )
    sw = metrics["sign_switches"]["tail_per_edge_per_second"]
    lines += [
        "",
        f"Sign switches in the tail, per edge per second: {_per_edge(sw, large, 0, 'f')}.",
    ]
    if s.get("sensing") and "communication" in metrics:
        rate = metrics["communication"]["messages_per_second_per_edge"]
        lines += [
            "",
            f"Samples delivered per edge per second: {_per_edge(rate, large, 1, 'f')} "
            f"(the ideal sensor: {1 / s['dt']:.0f}).",
        ]
    if large:
        lines += ["", "Each edge's value of these lines is in metrics.json."]
    return lines


def _per_edge(values: list[float], large: bool, digits: int, style: str = "g") -> str:
    """Every edge's value, or for a large team their spread (:func:`.bands.spread`)."""
    if large:
        return spread(values) + " edges"
    if style == "f":
        return ", ".join(f"{v:.{digits}f}" for v in values)
    return ", ".join(_fmt(v, digits) for v in values)


def _claims_lines(metrics: dict[str, Any]) -> list[str]:
    lines = [
        "",
        "## Paper claims",
        "",
        "| claim | paper | criterion | measured | verdict |",
        "| --- | --- | --- | --- | --- |",
    ]
    for c in metrics["claims"]:
        cells = [c["claim"], c["paper"], c["criterion"], c["measured"], f"**{c['verdict']}**"]
        lines.append("| " + " | ".join(x.replace("|", "\\|") for x in cells) + " |")
    th = metrics["thresholds"]
    return [
        *lines,
        "",
        "Thresholds: formation converged when the tail max of max_k |z~_k| is below "
        f"the tolerance {metrics['tolerance']:g} m; a signal the paper proves tends to 0 "
        f"converged to its band when its tail max is at most {th['rel_converged']:g} of "
        f"its peak, and is shrinking (not settled at T) when at most "
        f"{th['rel_shrinking']:g}. A sampled loop holds each sign for dt, so errors "
        "settle in a band that shrinks with dt instead of reaching 0.",
        "",
    ]


def _figure_lines(metrics: dict[str, Any], figures: dict[str, str]) -> list[str]:
    s, paper_figs = metrics["scenario"], metrics.get("paper_figures", {})
    lines = ["## Figures", ""]
    if "figures_skipped" in metrics:
        lines += [metrics["figures_skipped"][0].upper() + metrics["figures_skipped"][1:] + ".", ""]
    for name, rel in figures.items():
        ref = (
            f"paper {paper_figs[name]}" if name in paper_figs else "not a paper figure for this run"
        )
        captions = TEAM_CAPTIONS if large_team(s["n"], s["m"]) else {}
        caption = _disturbance_caption(s) if name == "disturbance" else FIGURE_CAPTIONS[name]
        caption = captions.get(name, caption)
        lines += [f"### {name} ({ref})", "", caption + ".", "", f"![{name}]({rel})", ""]
    return lines


def _bag_lines(topics: dict[str, Any] | None) -> list[str]:
    if not topics:
        return []
    total_m = sum(v["messages"] for v in topics.values())
    total_b = sum(v["bytes"] for v in topics.values())
    lines = ["## Bag", "", "| topic | type | messages | bytes |", "| --- | --- | --- | --- |"]
    lines += [f"| {t} | {v['type']} | {v['messages']} | {v['bytes']} |" for t, v in topics.items()]
    return [*lines, f"| total | | {total_m} | {total_b} |", ""]


def analyze_run(
    run_dir: Path, tolerance: float = 0.05, *, run_info: RunInfo | None = None
) -> dict[str, Any]:
    """Analyse one run directory; writes metrics.json, figures/*.png and report.md there and
    returns the metrics dict. ``run_info`` (wall time, ...) overrides DIR/run.json."""

    loaded = load_run(run_dir)
    run_dir, s = loaded.run_dir, loaded.scenario
    with np.errstate(all="ignore"), warnings.catch_warnings():  # a run that overflowed:
        warnings.simplefilter("ignore", RuntimeWarning)  # its infinities are said below
        metrics = compute_metrics(loaded.trajectory, tolerance=tolerance)
    info = run_info if run_info is not None else loaded.run_info
    metrics["run"] = info.to_json() if info is not None else None
    metrics["source"] = loaded.source
    metrics["scenario"] = _scenario_block(s)
    metrics["thresholds"] = {
        "tolerance": tolerance,
        "rel_converged": REL_CONVERGED,
        "rel_shrinking": REL_SHRINKING,
    }
    metrics["claims"] = paper_claims(s, metrics)
    metrics["paper_figures"] = covering(s).paper_figures
    if loaded.topics is not None:
        metrics["bag_topics"] = loaded.topics
    nodes = (info.realtime if isinstance(info, RunSummary) else None) or loaded.realtime
    if nodes:
        metrics["realtime"] = realtime_block(
            nodes, s.rates.control_rate_hz, metrics["formation_error"]["tail_max"]
        )
    fig_dir = run_dir / "figures"
    for stale in FIGURE_CAPTIONS:  # from an earlier analysis of another kind of run
        (fig_dir / f"{stale}.png").unlink(missing_ok=True)
    skipped = unplottable(loaded.trajectory)
    if skipped is not None:
        metrics["figures_skipped"] = f"no figure drawn: {skipped}"
    paths = {} if skipped else write_figures(loaded.trajectory, s, fig_dir, tolerance=tolerance)
    figures = {name: os.path.relpath(p, run_dir) for name, p in paths.items()}
    metrics["figures"] = figures
    files.write_text(run_dir / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    files.write_text(run_dir / "report.md", render_report(metrics, figures))
    return metrics
