"""The paper's Sec. 6 figures from a :class:`Trajectory`, as PNG files (matplotlib, Agg).

Figure numbers are those of the compiled paper, with the LaTeX label in brackets (the
source's labels skip numbers: Fig. 1 is ``fig:f2``, Fig. 2 ``fig:f3``, ...):

======================  =================================================================
run                     figures
======================  =================================================================
A leader-only (Prop. 2) Fig. 1 [f2] trajectories, Fig. 2 [f3] z~_1/sign/u~_1, Fig. 3 [f5] v^r
B Case I (Cor. 1)       Fig. 4 [f7] w^d, theta~, xi, eta~, z~;  Fig. 5 [f8] z~_1/sign/u~_1
C Case II (Cor. 2)      Fig. 6 [f10] w^d, theta~, xi, z~;       Fig. 7 [f11] z~_1/sign/u~_1
D Sec. 5 observer       Fig. 8 [f12] ... + xi~;                 Fig. 9 [f13] z~_1/sign/u~_1
======================  =================================================================

Every ``figure_*(traj, scenario, path) -> Path`` is pure: it reads the arrays, writes one PNG
and returns its path. Long runs are decimated for plotting: positions by stride, everything
that chatters by min/max envelope (:func:`envelope`), so a switching band stays a band.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # before anything imports pyplot: no display here

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from numpy.typing import NDArray

from binform_sim.analysis.bands import is_large
from binform_sim.analysis.disturbance_figure import figure_disturbance
from binform_sim.analysis.metrics import (
    TAIL_FRACTION,
    formation_error,
    norms,
    tail_start,
    time_to_tolerance,
)
from binform_sim.analysis.plotting import (
    AXES,
    BUCKETS,
    ZOOM_SECONDS,
    agent_color,
    band,
    draw_formation,
    envelope,
    save,
    stride,
    tail_window,
    title,
)
from binform_sim.analysis.team_figures import edge_norm_bands, team_trajectories, team_velocities
from binform_sim.run.finite import first_non_finite
from binform_sim.scenario import Scenario
from binform_sim.scenario.graph import desired_positions
from binform_sim.trajectory import Trajectory

Array = NDArray[np.float64]


def applicable_figures(s: Scenario) -> list[str]:
    """Names of the figures that make sense for this run, in report order."""
    names = ["trajectories", "switching"]
    if s.known_to == "leader":
        names.append("velocities")  # with v* known to all, v^r_i = v* trivially
    if any(d is not None for d in s.disturbances):
        names.append("disturbance")
    names.append("formation_error")
    return names


# ----------------------------------------------------------------------------- Fig. 1


def figure_trajectories(traj: Trajectory, scenario: Scenario, path: Path) -> Path:
    """Paper Fig. 1: the agents in the plane, start markers, and the final formation (edges
    between the final positions, with the desired shape overlaid in a zoom inset). For p = 1
    positions are plotted against time; for p = 3 the first two axes are shown. A large
    team's (:func:`.bands.is_large`): :func:`.team_figures.team_trajectories`."""
    if is_large(scenario):
        return team_trajectories(traj, scenario, path)
    s, x = scenario, traj.x
    idx = stride(traj.t.size)
    if s.p == 1:
        fig = Figure(figsize=(10, 6))
        ax = fig.add_subplot()
        for i in range(s.n):
            ax.plot(traj.t[idx], x[idx, i, 0], color=agent_color(i), label=f"agent {i + 1}")
            ax.plot(traj.t[0], x[0, i, 0], "o", mfc="none", color=agent_color(i))
        ax.set_xlabel("t (s)")
        ax.set_ylabel("position x (m)")
        ax.legend(loc="upper left")
        ax.grid(alpha=0.3)
        ax.set_title(title(s, "trajectories", "positions x_i(t) (p = 1)", "Fig. 1"))
        fig.subplots_adjust(left=0.08, right=0.97, bottom=0.09, top=0.89)
        return save(fig, path)
    fig = Figure(figsize=(9, 8.5))
    ax = fig.add_subplot()
    final = x[-1, :, :2]
    for i in range(s.n):
        c = agent_color(i)
        ax.plot(
            x[idx, i, 0],
            x[idx, i, 1],
            color=c,
            lw=1.2,
            label=f"agent {i + 1}" + (" (leader)" if s.leader == i + 1 else ""),
        )
        ax.plot(*x[0, i, :2], "o", mfc="white", color=c, ms=7)
        ax.plot(*final[i], "s", color=c, ms=6)
    draw_formation(ax, s, x[0, :, :2], color="0.6", lw=0.8, ls=":")
    draw_formation(ax, s, final, color="k", lw=1.2)
    handles, _ = ax.get_legend_handles_labels()
    handles += [
        Line2D([], [], marker="o", mfc="white", color="0.3", ls="", label="start"),
        Line2D([], [], marker="s", color="0.3", ls="", label=f"t = {traj.t[-1]:g} s"),
        Line2D([], [], color="k", lw=1.2, label="final formation (edges)"),
    ]
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.set_xlabel(r"$x_{i,1}$ (m)")
    ax.set_ylabel(r"$x_{i,2}$ (m)")
    what = "agents in the plane" + (" (projection on axes 1, 2)" if s.p == 3 else "")
    ax.set_title(title(s, "trajectories", what, "Fig. 1"), fontsize=10)
    inset = ax.inset_axes((0.56, 0.04, 0.42, 0.42))
    desired = desired_positions(s.n, s.edges, s.z_star)[:, :2] + final.mean(axis=0)
    draw_formation(inset, s, desired, color="tab:red", lw=2.5, alpha=0.35)
    draw_formation(inset, s, final, color="k", lw=1.0)
    for i in range(s.n):
        inset.plot(*final[i], "s", color=agent_color(i), ms=5)
        inset.annotate(str(i + 1), final[i], textcoords="offset points", xytext=(4, 4), fontsize=8)
    inset.set_aspect("equal", adjustable="datalim")
    inset.margins(0.25)
    inset.tick_params(labelsize=7)
    inset.set_title(f"final formation at t = {traj.t[-1]:g} s (m)", fontsize=8)
    handles.append(
        Line2D([], [], color="tab:red", lw=2.5, alpha=0.35, label="desired shape z* (inset)")
    )
    ax.legend(handles=handles, loc="upper left", fontsize=8)
    fig.subplots_adjust(left=0.09, right=0.97, bottom=0.07, top=0.92)
    return save(fig, path)


# ----------------------------------------------------------------------------- Figs. 2/5/7/9


def figure_switching(
    traj: Trajectory, scenario: Scenario, path: Path, edge: int = 1, agent: int = 1, axis: int = 0
) -> Path:
    """Paper Figs. 2, 5, 7, 9 (labels f3, f8, f11, f13): the x-component of z~_1, sign(z~_1)
    and agent 1's formation input u~_1 = u^_1 over the run, with the last second zoomed in to
    show the switching between +1 and -1."""
    s, t = scenario, traj.t
    c = AXES[axis]
    rows = [
        (traj.z_error[:, edge - 1, axis], rf"$\tilde z_{{{edge},{c}}}$ (m)", "C0"),
        (traj.signs[:, edge - 1, axis], rf"sign $\tilde z_{{{edge},{c}}}$ (-)", "C3"),
        (traj.u_hat[:, agent - 1, axis], rf"$\tilde u_{{{agent},{c}}}$ (-)", "C2"),
    ]
    fig = Figure(figsize=(12, 8))
    grid = fig.add_gridspec(3, 2, width_ratios=[3, 1.2])
    zoom = tail_window(t)
    first: Axes | None = None
    for r, (y, label, color) in enumerate(rows):
        ax = fig.add_subplot(grid[r, 0], sharex=first)
        first = first or ax
        band(ax, t, y, color=color, label=label.split(" (")[0])
        ax.axvspan(t[zoom.start], t[-1], color="0.85", zorder=0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
        zax = fig.add_subplot(grid[r, 1])
        tz, yz = t[zoom], y[zoom]
        if tz.size > 2 * BUCKETS:
            band(zax, tz, yz, color=color)
        else:
            zax.plot(tz, yz, color=color, lw=0.8, drawstyle="steps-post")
        zax.grid(alpha=0.3)
        zax.tick_params(labelsize=8)
        if r == 0:
            zax.set_title(f"zoom: last {ZOOM_SECONDS:g} s", fontsize=9)
            ax.set_title(
                title(
                    s,
                    "switching",
                    rf"x-component of $\tilde z_{{{edge}}}$, "
                    rf"sign $\tilde z_{{{edge}}}$ and $\tilde u_{{{agent}}}$",
                    "Fig. 2",
                ),
                fontsize=10,
            )
        if r == 2:
            ax.set_xlabel("t (s)")
            zax.set_xlabel("t (s)")
        else:
            ax.tick_params(labelbottom=False)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.07, top=0.91, wspace=0.15, hspace=0.22)
    return save(fig, path)


# ----------------------------------------------------------------------------- Fig. 3


def figure_velocities(traj: Trajectory, scenario: Scenario, path: Path) -> Path:
    """Paper Fig. 3 (label f5): every agent's reference velocity v^r_i (the leader's is v*,
    the followers' their internal-model estimate Gamma^v eta_i) against v*, per component.
    A large team's: :func:`.team_figures.team_velocities`."""
    if is_large(scenario):
        return team_velocities(traj, scenario, path)
    s, t = scenario, traj.t
    fig = Figure(figsize=(11, 3.2 * s.p + 0.8))
    first: Axes | None = None
    for a in range(s.p):
        ax = fig.add_subplot(s.p, 1, a + 1, sharex=first)
        first = first or ax
        for i in range(s.n):
            tag = " (leader)" if s.leader == i + 1 else ""
            band(ax, t, traj.v_r[:, i, a], color=agent_color(i), label=rf"$v^r_{{{i + 1}}}${tag}")
        ax.plot(t[stride(t.size)], traj.v_star[stride(t.size), a], "k--", lw=1.5, label=r"$v^*$")
        ax.set_ylabel(rf"$v^r_{{i,{AXES[a]}}}$ (m/s)")
        ax.grid(alpha=0.3)
        if a < s.p - 1:
            ax.tick_params(labelbottom=False)
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
        if a == 0:
            ax.set_title(
                title(
                    s,
                    "velocities",
                    r"estimated reference velocities $v^r_i$ "
                    r"and $v^*$ (x: top, y: bottom)",
                    "Fig. 3",
                ),
                fontsize=10,
            )
    fig.axes[-1].set_xlabel("t (s)")
    fig.subplots_adjust(left=0.08, right=0.86, bottom=0.08, top=0.9, hspace=0.15)
    return save(fig, path)


# ----------------------------------------------------------------------------- error norm


def figure_formation_error(
    traj: Trajectory, scenario: Scenario, path: Path, tolerance: float = 0.05
) -> Path:
    """The formation error e(t) = max_k |z~_k(t)| on a log scale with the tolerance line and
    the settling time (not a paper figure: Props. 1-3 claim e -> 0); for a large team also
    the percentile bands of the per-edge |z~_k| under it."""
    s, t = scenario, traj.t
    e = formation_error(traj.z_error)
    _, settle = time_to_tolerance(t, e, tolerance)
    fig = Figure(figsize=(11, 4.5))
    ax = fig.add_subplot()
    te, ye = envelope(t, np.where(e > 0, e, np.nan))
    ax.semilogy(te, ye, color="C0", lw=0.8, label=r"$\max_k |\tilde z_k(t)|$")
    extra, bottom = edge_norm_bands(ax, t, norms(traj.z_error)) if is_large(s) else ([], None)
    ax.axhline(tolerance, color="C3", ls="--", label=f"tolerance {tolerance:g} m")
    tail_from = t[tail_start(t.size)]
    ax.axvspan(
        tail_from,
        t[-1],
        color="0.88",
        zorder=0,
        label=f"tail (last {TAIL_FRACTION:.0%}) of the metrics",
    )
    if settle is not None:
        ax.axvline(settle, color="C2", ls=":", label=f"stays below from t = {settle:.2f} s")
    positive = e[e > 0]
    if positive.size:
        ax.set_ylim(bottom=max(np.percentile(positive, 0.5) / 2, positive.max() * 1e-6))
    if bottom is not None:  # a large team: down to its edges' 5 % line
        ax.set_ylim(bottom=min(ax.get_ylim()[0], bottom))
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$\max_k |\tilde z_k|$ (m)")
    ax.grid(alpha=0.3, which="both")
    if extra:
        handles, _ = ax.get_legend_handles_labels()
        ax.legend(handles=handles + extra, loc="upper right", fontsize=8)
    else:
        ax.legend(loc="upper right", fontsize=8)
    ax.set_title(
        f"Formation error norm (log scale); the paper proves it tends to 0\n{s.name} "
        f"(dt = {s.dt:g} s, T = {s.duration:g} s)",
        fontsize=10,
    )
    fig.subplots_adjust(left=0.08, right=0.97, bottom=0.12, top=0.87)
    return save(fig, path)


FIGURES: dict[str, Callable[..., Path]] = {
    "trajectories": figure_trajectories,
    "switching": figure_switching,
    "velocities": figure_velocities,
    "disturbance": figure_disturbance,
    "formation_error": figure_formation_error,
}


PLOT_LIMIT = 1e100  # beyond it matplotlib's limits and margins overflow (1e300 did)


def unplottable(traj: Trajectory) -> str | None:
    """Why the figures of ``traj`` cannot be drawn (a value not finite, or beyond
    PLOT_LIMIT), or None."""
    bad = first_non_finite(traj)
    if bad is not None:
        return bad.describe()
    for f in fields(traj):
        a = np.asarray(getattr(traj, f.name), dtype=np.float64)
        finite = np.abs(a[np.isfinite(a)])
        if finite.size and float(finite.max()) > PLOT_LIMIT:
            return f"{f.name} reaches {float(finite.max()):.3g}, beyond {PLOT_LIMIT:.0e}"
    return None


def write_figures(
    traj: Trajectory, scenario: Scenario, out_dir: Path, tolerance: float = 0.05
) -> dict[str, Path]:
    """Every applicable figure as ``out_dir/<name>.png``; returns name -> path."""
    out: dict[str, Path] = {}
    for name in applicable_figures(scenario):
        kwargs = {"tolerance": tolerance} if name == "formation_error" else {}
        out[name] = FIGURES[name](traj, scenario, Path(out_dir) / f"{name}.png", **kwargs)
    return out
