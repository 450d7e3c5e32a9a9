"""A sweep's plots (matplotlib, Agg): the tail band against each numeric swept field on
log-log axes with the fitted power law, and the communication trade-off (sensor messages per
edge per second against the band)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # before anything imports pyplot: no display here

import numpy as np
from matplotlib.figure import Figure

from binform_common import files
from binform_sim.sweep.table import SlopeFit, fixed_text, is_positive_number

DPI = 110
LABELS = {  # x-axis labels of the fields the issue names; any other field shows its path
    "time.dt": "sampling period dt (s)",
}


def file_stem(path: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", path)


def _label(path: str) -> str:
    return LABELS.get(path, path)


def band_plot(axis: str, fits: list[SlopeFit], rows: list[dict[str, Any]], out: Path) -> Path:
    """Band against ``axis``: every point that ran, one fitted line (slope and CI in the
    legend) per combination of the other swept fields; failed points as ticks at the bottom."""
    fig = Figure(figsize=(7.5, 5.5))
    ax = fig.add_subplot()
    mine = [f for f in fits if f.axis == axis]
    for n, f in enumerate(mine):
        color = f"C{n % 10}"
        x, band = np.array(f.x), np.array(f.band)
        fixed = fixed_text(f.fixed)
        ax.loglog(x, band, "o", color=color, ms=6, label=fixed or "points")
        xs = np.geomspace(x.min(), x.max(), 50)
        ax.loglog(
            xs,
            np.exp(f.fit.intercept) * xs**f.fit.slope,
            "-",
            color=color,
            lw=1.2,
            label=f"fit: slope {f.fit.text()}",
        )
    fitted = {(x, b) for f in mine for x, b in zip(f.x, f.band)}
    alone = [
        (r[axis], r["band"])
        for r in rows
        if r["status"] == "ok"
        and is_positive_number(r[axis])
        and is_positive_number(r["band"])
        and (float(r[axis]), float(r["band"])) not in fitted
    ]
    if alone:
        ax.loglog(*zip(*alone), "o", color="0.5", label="points without a fit")
    failed = [r[axis] for r in rows if r["status"] != "ok" and is_positive_number(r[axis])]
    if failed:
        ax.plot(
            failed,
            np.full(len(failed), 0.0),
            "x",
            color="tab:red",
            transform=ax.get_xaxis_transform(),
            clip_on=False,
            label=f"failed ({len(failed)})",
        )
    ax.set_xlabel(_label(axis))
    ax.set_ylabel(r"tail band $\max_k |\tilde z_k|$ over the last 10 % (m)")
    ax.grid(alpha=0.3, which="both")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="best")
    ax.set_title(f"Tail band against {axis} (log-log)", fontsize=10)
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.11, top=0.93)
    path = out / f"band_vs_{file_stem(axis)}.png"
    with files.replaced(path) as temporary:  # every label inside the picture
        fig.savefig(temporary, dpi=DPI, bbox_inches="tight")
    return path


def communication_plot(
    series_axes: list[str], rows: list[dict[str, Any]], out: Path
) -> Path | None:
    """Messages per edge per second against the band, log-log: the sensor's messages as
    counted (periodic today: one per step), and those a send-on-change sensor would need for
    the same signs; one series per value of the non-numeric swept fields."""
    ok = [r for r in rows if r["status"] == "ok" and is_positive_number(r["band"])]
    if not ok:
        return None
    fig = Figure(figsize=(7.5, 5.5))
    ax = fig.add_subplot()
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in ok:
        key = ", ".join(f"{a} = {r[a]}" for a in series_axes)
        groups.setdefault(key, []).append(r)
    for n, (key, group) in enumerate(groups.items()):
        prefix = f"{key}: " if key else ""
        band = [r["band"] for r in group]
        sent = [r["messages_per_edge_per_s"] for r in group]
        ax.loglog(sent, band, "o-", color=f"C{n % 10}", label=f"{prefix}sensor messages (as sent)")
        change = [r["on_change_per_edge_per_s"] for r in group]
        if all(is_positive_number(c) for c in change):
            ax.loglog(
                change,
                band,
                "s",
                mfc="none",
                color=f"C{n % 10}",
                label=f"{prefix}send on change (same signs)",
            )
    ax.set_xlabel("messages per edge per second")
    ax.set_ylabel(r"tail band $\max_k |\tilde z_k|$ (m)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="best")
    ax.set_title("Communication against accuracy", fontsize=10)
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.11, top=0.93)
    path = out / "communication.png"
    with files.replaced(path) as temporary:  # every label inside the picture
        fig.savefig(temporary, dpi=DPI, bbox_inches="tight")
    return path
