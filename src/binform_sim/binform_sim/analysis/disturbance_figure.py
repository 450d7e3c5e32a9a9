"""Figs. 4, 6 and 8 of the paper [f7, f10, f12]: a disturbed run's exosystem state w^d, the
error theta~, the velocity error xi, the formation error z~, and where the run has them the
followers' eta~ (Fig. 4) and the observer error xi~ (Fig. 8), one panel each (matplotlib,
Agg); :mod:`.figures` lists which run gets which figure. A large team's panels
(:func:`.bands.is_large`) hold percentile bands over its agents (edges) and a sample of them."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # before anything imports pyplot: no display here

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from numpy.typing import NDArray

from binform_sim.analysis.bands import is_large, sample_indices
from binform_sim.analysis.plotting import (
    STYLES,
    agent_color,
    band,
    edge_color,
    edge_label,
    save,
    title,
)
from binform_sim.analysis.team_figures import band_legend, draw_bands, sample_label
from binform_sim.scenario import Scenario
from binform_sim.trajectory import Trajectory

Array = NDArray[np.float64]


def _x_components(gamma: Array, axis: int = 0) -> list[int]:
    """Exosystem components that drive the given output axis (nonzero entries of Gamma)."""
    return [int(j) for j in np.flatnonzero(gamma[axis])]


def _team_lines(ax: Axes, t: Array, series: list[tuple[int, int, Array]], symbol: str) -> None:
    """A large team's (agent, component, y) curves: their percentile bands and a sample."""
    agents = sorted({i for i, _, _ in series})
    comps = sorted({j for _, j, _ in series})
    y = np.stack([v for _, _, v in series], axis=1)
    sample = sample_indices(len(series))
    draw_bands(ax, t, y, sample)
    many = len(comps) > 1
    what = f"over {len(agents)} agents" + (f" x {len(comps)} comp." if many else "")
    ids = [f"{series[k][0] + 1}" + (f".{series[k][1] + 1}" if many else "") for k in sample]
    band_legend(ax, what, sample_label(sample, ids=ids))


def _agent_lines(
    ax: Axes, t: Array, series: list[tuple[int, int, Array]], symbol: str, large: bool = False
) -> None:
    """Plot (agent, component, y) curves: colour = agent, line style = component (colour =
    component when there is one agent); a large team's as bands (:func:`_team_lines`)."""
    comps = sorted({j for _, j, _ in series})
    agents = sorted({i for i, _, _ in series})
    if large and len(agents) > 1:
        _team_lines(ax, t, series, symbol)
        return
    if len(agents) == 1 and len(comps) > 1:
        for _, j, y in series:
            band(ax, t, y, color=f"C{comps.index(j) % 10}")
        ax.legend(
            handles=[
                Line2D([], [], color=f"C{n % 10}", label=f"{symbol} comp. {j + 1}")
                for n, j in enumerate(comps)
            ],
            loc="center left",
            bbox_to_anchor=(1.01, 0.5),
            fontsize=7,
        )
        return
    for i, j, y in series:
        style = STYLES[comps.index(j) % len(STYLES)]
        band(ax, t, y, color=agent_color(i), ls=style)
    handles = [Line2D([], [], color=agent_color(i), label=f"agent {i + 1}") for i in agents]
    if len(comps) > 1:
        handles += [
            Line2D([], [], color="0.3", ls=STYLES[n % len(STYLES)], label=f"{symbol} comp. {j + 1}")
            for n, j in enumerate(comps)
        ]
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7)


def _disturbance_panels(traj: Trajectory, s: Scenario) -> list[tuple[str, Callable[[Axes], None]]]:
    """(y-label, draw) per panel, in the order of the paper's captions."""
    t = traj.t
    exosystems = {i: d.exosystem for i, d in enumerate(s.disturbances) if d is not None}
    agents = list(exosystems)
    comps = {i: _x_components(exosystems[i].gamma) for i in agents}
    w = traj.w_d[:, agents]
    same = (w == w[:, :1]) | (np.isnan(w) & np.isnan(w[:, :1]))
    identical = bool(same.all())  # every disturbed agent's w^d equal to the first's
    large = is_large(s)
    panels: list[tuple[str, Callable[[Axes], None]]] = []
    if identical:
        r = exosystems[agents[0]].size
        w_series = [(agents[0], j, traj.w_d[:, agents[0], j]) for j in range(r)]
        w_label = r"$w^d_i$ (-), same for all $i$"
    else:
        w_series = [(i, j, traj.w_d[:, i, j]) for i in agents for j in comps[i]]
        w_label = r"$w^d_i$ (-), x comp."
    panels.append((w_label, lambda ax: _agent_lines(ax, t, w_series, "w", large)))
    with_theta = [i for i in agents if not np.all(np.isnan(traj.theta[:, i]))]
    if with_theta:
        err = traj.theta - traj.w_d
        th = [(i, j, err[:, i, j]) for i in with_theta for j in comps[i]]
        label = r"$\tilde\theta_i$ (-), x comp."
        panels.append((label, lambda ax: _agent_lines(ax, t, th, "θ", large)))
    if s.variant == "observer":
        xe = traj.xi - traj.xi_hat
        panels.append(
            (
                r"$\tilde\xi_{i,x}$ (m/s)",
                lambda ax: _agent_lines(
                    ax,
                    t,
                    [(i, 0, xe[:, i, 0]) for i in range(s.n) if not np.all(np.isnan(xe[:, i, 0]))],
                    "ξ",
                    large,
                ),
            )
        )
    panels.append(
        (
            r"$\xi_{i,x}$ (m/s)",
            lambda ax: _agent_lines(
                ax, t, [(i, 0, traj.xi[:, i, 0]) for i in range(s.n)], "ξ", large
            ),
        )
    )
    followers = [i for i in range(s.n) if not np.all(np.isnan(traj.eta[:, i]))]
    if followers:
        ee = traj.eta - traj.w_v[:, None, :]
        vc = _x_components(s.velocity.gamma)
        panels.append(
            (
                r"$\tilde\eta_i$ (m/s), x comp.",
                lambda ax: _agent_lines(
                    ax, t, [(i, j, ee[:, i, j]) for i in followers for j in vc], "η", large
                ),
            )
        )

    def edges(ax: Axes) -> None:
        if large:
            sample = sample_indices(s.m)
            draw_bands(ax, t, traj.z_error[:, :, 0], sample)
            band_legend(ax, f"over {s.m} edges", sample_label(sample))
            return
        for k in range(s.m):
            band(ax, t, traj.z_error[:, k, 0], color=edge_color(k), label=edge_label(s, k))
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=7)

    panels.append((r"$\tilde z_{k,x}$ (m)", edges))
    return panels


def figure_disturbance(traj: Trajectory, scenario: Scenario, path: Path) -> Path:
    """Paper Figs. 4, 6, 8 (labels f7, f10, f12): the disturbance exosystem states w^d, the
    estimation error theta~ = theta - w^d, the observer error xi~ = xi - xi^ (Sec. 5), the
    velocity error xi, the followers' eta~ = eta - w^v and z~, x components, over time."""
    s = scenario
    panels = _disturbance_panels(traj, s)
    fig = Figure(figsize=(12, 2.1 * len(panels) + 1.0))
    first: Axes | None = None
    for r, (label, draw) in enumerate(panels):
        ax = fig.add_subplot(len(panels), 1, r + 1, sharex=first)
        first = first or ax
        draw(ax)
        ax.axhline(0, color="0.5", lw=0.5)
        ax.set_ylabel(label, fontsize=9)
        ax.grid(alpha=0.3)
        if r < len(panels) - 1:
            ax.tick_params(labelbottom=False)
        if r == 0:
            names = [lbl.split(" (")[0] for lbl, _ in panels]
            ax.set_title(title(s, "disturbance", ", ".join(names), "Fig. 4"), fontsize=10)
    fig.axes[-1].set_xlabel("t (s)")
    fig.subplots_adjust(
        left=0.08,
        right=0.8 if is_large(s) else 0.85,  # a large team's legends are wider
        bottom=0.6 / fig.get_figheight(),
        top=1 - 0.75 / fig.get_figheight(),
        hspace=0.22,
    )
    return save(fig, path)
