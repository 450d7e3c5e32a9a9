"""Figs. 1 and 3 of a large team (:func:`binform_sim.analysis.bands.is_large`), bounded in
size and drawing time whatever N: percentile bands over the agents, :data:`SAMPLE` agents
drawn one by one, every agent's start and final position as points, the final formation's
edges as one collection (matplotlib, Agg). :mod:`.figures` calls these for a large team;
the paper's runs (N = 5) keep the figures drawn agent by agent.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # before anything imports pyplot: no display here

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from numpy.typing import NDArray

from binform_sim.analysis.bands import SAMPLE, percentile_bands, sample_indices, tree_positions
from binform_sim.analysis.plotting import AXES, agent_color, envelope, save, stride, title
from binform_sim.scenario import Scenario
from binform_sim.trajectory import Trajectory

Array = NDArray[np.float64]


def band_handles(color: str = "C0", prefix: str = "") -> list[Any]:
    """Legend entries of :func:`draw_bands` (three, whatever the team's size)."""
    return [
        Patch(color=color, alpha=0.15, label=f"{prefix}min-max"),
        Patch(color=color, alpha=0.35, label=f"{prefix}5-95 %"),
        Line2D([], [], color=color, lw=1.4, label=f"{prefix}median"),
    ]


def band_legend(ax: Axes, what: str, sampled: str, *extra: Any, **where: Any) -> None:
    """A legend titled ``what`` (e.g. "over 200 agents"): the bands, the sample (its label
    ``sampled``: :func:`sample_label`) and ``extra``; beside the axes unless ``where`` says
    otherwise."""
    handles = [*band_handles(), Line2D([], [], color="0.4", lw=0.6, label=sampled), *extra]
    where = where or {"loc": "center left", "bbox_to_anchor": (1.01, 0.5)}
    ax.legend(handles=handles, title=what, title_fontsize=7, fontsize=7, **where)


def draw_bands(
    ax: Axes,
    t: Array,
    y: Array,
    sample: list[int],
    color: str = "C0",
    log: bool = False,
) -> Array:
    """The percentile bands of ``y`` (samples, E) over its entities, and the entities in
    ``sample`` as thin lines (min/max envelopes) in their agent colours; returns the bands
    (:func:`.bands.percentile_bands`). ``log``: values <= 0 are left out of the bands (a
    log axis cannot show them)."""
    tb, bands = percentile_bands(t, y)
    lo, p5, p50, p95, hi = bands
    if log:
        lo, p5, p50 = (np.where(v > 0, v, np.nan) for v in (lo, p5, p50))
    ax.fill_between(tb, lo, hi, color=color, alpha=0.15, lw=0)
    ax.fill_between(tb, p5, p95, color=color, alpha=0.35, lw=0)
    ax.plot(tb, p50, color=color, lw=1.4)
    for n, e in enumerate(sample):
        te, ye = envelope(t, y[:, e])
        ax.plot(te, ye, color=agent_color(n + 1), lw=0.6, alpha=0.9)
    return bands


def sample_label(sample: list[int], what: str = "", ids: list[str] | None = None) -> str:
    """'10 sampled agents (1, 112, ..., 1000)': short enough for a legend."""
    ids = ids or [str(i + 1) for i in sample]
    shown = ", ".join(ids) if len(ids) <= 3 else f"{ids[0]}, {ids[1]}, ..., {ids[-1]}"
    return f"{len(sample)} sampled{' ' + what if what else ''} ({shown})"


def _positions_vs_time(traj: Trajectory, s: Scenario, path: Path, sample: list[int]) -> Path:
    """Fig. 1 of a large team in one dimension: the positions' bands against time."""
    fig = Figure(figsize=(10, 6))
    ax = fig.add_subplot()
    draw_bands(ax, traj.t, traj.x[:, :, 0], sample)
    band_legend(ax, f"x_i over the {s.n} agents", sample_label(sample), loc="upper left")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("position x (m)")
    ax.grid(alpha=0.3)
    ax.set_title(title(s, "trajectories", "positions x_i(t) (p = 1)", "Fig. 1"))
    fig.subplots_adjust(left=0.08, right=0.97, bottom=0.09, top=0.89)
    return save(fig, path)


def team_trajectories(traj: Trajectory, scenario: Scenario, path: Path) -> Path:
    """Fig. 1 of a large team: for p >= 2, left, every agent's start and final position as
    points and the paths of :data:`SAMPLE` agents (the leader among them); right, the final
    positions over the desired shape z* (placed at their centroid). For p = 1 the
    positions' percentile bands over the agents against time."""
    s, x = scenario, traj.x
    sample = sample_indices(s.n, SAMPLE, include=s.leader - 1 if s.leader else None)
    if s.p == 1:
        return _positions_vs_time(traj, s, path, sample)
    fig = Figure(figsize=(14, 7.5))
    ax, shape = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    start, final = x[0, :, :2], x[-1, :, :2]
    dot = min(1.0, float(np.sqrt(1000 / s.n)))  # smaller points above 1,000 agents
    ax.scatter(
        start[:, 0], start[:, 1], s=8 * dot, facecolors="none", edgecolors="0.6", linewidths=0.6
    )
    ax.scatter(final[:, 0], final[:, 1], s=5 * dot, color="k", linewidths=0)
    idx = stride(traj.t.size)
    for n, i in enumerate(sample):
        ax.plot(x[idx, i, 0], x[idx, i, 1], color=agent_color(n + 1), lw=1.2)
        ax.plot(*final[i], "s", color=agent_color(n + 1), ms=5)
    who = sample_label(sample, "paths") + (f", leader {s.leader}" if s.leader else "")
    handles = [
        Line2D([], [], marker="o", mfc="none", color="0.6", ls="", ms=4, label="start (all)"),
        Line2D([], [], marker="o", color="k", ls="", ms=3, label=f"t = {traj.t[-1]:g} s (all)"),
        Line2D([], [], color="0.3", lw=1.2, marker="s", ms=4, label=who),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.07), fontsize=8)
    what = f"{s.n} agents in the plane" + (" (projection on axes 1, 2)" if s.p == 3 else "")
    fig.suptitle(title(s, "trajectories", what, "Fig. 1"), fontsize=10)
    desired = tree_positions(s.n, s.edges, s.z_star)[:, :2] + final.mean(axis=0)
    shape.scatter(desired[:, 0], desired[:, 1], s=30 * dot, color="tab:red", alpha=0.35, lw=0)
    shape.scatter(final[:, 0], final[:, 1], s=4 * dot, color="k", linewidths=0)
    shape.legend(
        handles=[
            Line2D([], [], marker="o", color="tab:red", alpha=0.35, ls="", label="desired z*"),
            Line2D([], [], marker="o", color="k", ls="", ms=3, label=f"t = {traj.t[-1]:g} s"),
        ],
        loc="upper left",
        bbox_to_anchor=(0.0, -0.07),
        fontsize=8,
    )
    shape.set_title(f"final positions over the desired shape ({s.m} edges)", fontsize=9)
    for a in (ax, shape):
        a.set_aspect("equal", adjustable="datalim")
        a.grid(alpha=0.3)
        a.set_xlabel(r"$x_{i,1}$ (m)")
    ax.set_ylabel(r"$x_{i,2}$ (m)")
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.17, top=0.9, wspace=0.15)
    return save(fig, path)


def team_velocities(traj: Trajectory, scenario: Scenario, path: Path) -> Path:
    """Fig. 3 of a large team: per component, the percentile bands of the agents' reference
    velocities v^r_i against v*, and :data:`SAMPLE` agents' own v^r_i."""
    s, t = scenario, traj.t
    sample = sample_indices(s.n, SAMPLE, include=s.leader - 1 if s.leader else None)
    fig = Figure(figsize=(11, 3.2 * s.p + 0.8))
    first: Axes | None = None
    for a in range(s.p):
        ax = fig.add_subplot(s.p, 1, a + 1, sharex=first)
        first = first or ax
        draw_bands(ax, t, traj.v_r[:, :, a], sample)
        ax.plot(t[stride(t.size)], traj.v_star[stride(t.size), a], "k--", lw=1.5)
        ax.set_ylabel(rf"$v^r_{{i,{AXES[a]}}}$ (m/s)")
        ax.grid(alpha=0.3)
        if a < s.p - 1:
            ax.tick_params(labelbottom=False)
        vstar = Line2D([], [], color="k", ls="--", lw=1.5, label=r"$v^*$")
        band_legend(ax, rf"$v^r_i$ over {s.n} agents", sample_label(sample), vstar)
        if a == 0:
            what = r"estimated reference velocities $v^r_i$ and $v^*$ over the team"
            ax.set_title(title(s, "velocities", what, "Fig. 3"), fontsize=10)
    fig.axes[-1].set_xlabel("t (s)")
    fig.subplots_adjust(left=0.08, right=0.8, bottom=0.08, top=0.9, hspace=0.15)
    return save(fig, path)


def edge_norm_bands(ax: Axes, t: Array, norms: Array) -> tuple[list[Any], float | None]:
    """The formation-error figure's addition for a large team: the percentile bands of the
    per-edge |z~_k| (log axis). Returns their legend entries and a bottom for the y axis
    that shows the 5 % line (None if it is nowhere positive)."""
    p5 = draw_bands(ax, t, norms, [], color="C0", log=True)[1]
    low = p5[p5 > 0]
    bottom = float(low.min()) / 2 if low.size else None
    return band_handles("C0", rf"$|\tilde z_k|$ of {norms.shape[1]} edges: "), bottom
