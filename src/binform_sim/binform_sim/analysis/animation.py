"""An animation of a run (``binform animate``): the agents moving, each edge coloured by the
sign the sensor reports for it at that moment, and the desired shape as a ghost.

Frames are evenly spaced samples of the run; the view follows the team's centroid (the
formation travels with v*), so the shape stays readable. An edge is red when its sign is +1
on every axis (z_k - z_k* positive: "too far" along each axis), blue when -1 on every axis,
purple when mixed; the signs are printed at the edge's middle. The ghost is the desired shape
x* (:func:`~binform_sim.scenario.graph.desired_positions`) centred on the team's centroid.
MP4 (ffmpeg) when ffmpeg is present, else GIF (Pillow).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # before anything imports pyplot: no display here

import numpy as np
from matplotlib.animation import FFMpegWriter, PillowWriter, writers
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from numpy.typing import NDArray

from binform_common import files
from binform_sim.analysis.metrics import formation_error
from binform_sim.scenario import Scenario
from binform_sim.scenario.graph import desired_positions
from binform_sim.trajectory import Trajectory

Array = NDArray[np.float64]
TRAIL_SECONDS = 2.0
DPI = 80
FAR, CLOSE, MIXED = "tab:red", "tab:blue", "tab:purple"


class AnimationError(ValueError):
    """An animation that cannot be written as asked; the message says why and the fix."""


def ffmpeg_available() -> bool:
    return bool(writers.is_available("ffmpeg"))


def default_name() -> str:
    """animation.mp4 where ffmpeg is present, else animation.gif."""
    return "animation.mp4" if ffmpeg_available() else "animation.gif"


def frame_indices(samples: int, frames: int) -> NDArray[np.intp]:
    """``frames`` sample indices evenly spaced from the first to the last sample (all of
    them, once each, when the run has fewer samples)."""
    if frames < 1:
        raise AnimationError(f"--frames {frames}: give at least 1")
    if frames >= samples:
        return np.arange(samples)
    return np.round(np.linspace(0, samples - 1, frames)).astype(np.intp)


def sign_colour(signs: Array) -> str:
    """Red for +1 on every axis, blue for -1 on every axis, purple for a mix."""
    used = signs[np.isfinite(signs) & (signs != 0)]
    if used.size and np.all(used > 0):
        return FAR
    if used.size and np.all(used < 0):
        return CLOSE
    return MIXED


def sign_text(signs: Array) -> str:
    return "".join("+" if v > 0 else ("-" if v < 0 else "0") for v in signs if np.isfinite(v))


def _plane(x: Array, p: int) -> Array:
    """Positions as drawn: the first two axes; p = 1 puts agent i at height i."""
    if p >= 2:
        return x[..., :2]
    heights = np.broadcast_to(np.arange(x.shape[-2], dtype=float)[:, None], x.shape)
    return np.concatenate([x[..., :1], heights], axis=-1)


def write_animation(
    traj: Trajectory, s: Scenario, path: Path, frames: int = 200, fps: int = 20
) -> Path:
    """Write the animation to ``path`` (.mp4 needs ffmpeg, .gif uses Pillow); its path."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise AnimationError(f"--out {path}: give a .mp4 or .gif file")
    if suffix == ".mp4" and not ffmpeg_available():
        raise AnimationError(f"--out {path}: ffmpeg is not installed; write a .gif instead")
    if fps < 1:
        raise AnimationError(f"--fps {fps}: give at least 1")
    index = frame_indices(traj.t.size, frames)
    pos = _plane(traj.x, s.p)
    centroid = pos.mean(axis=1)
    ghost = _plane(desired_positions(s.n, s.edges, s.z_star), s.p)
    ghost = ghost - ghost.mean(axis=0)
    error = formation_error(traj.z_error)
    spread = np.abs(pos[index] - centroid[index, None, :]).max()
    half = 1.25 * max(float(spread), float(np.abs(ghost).max()), 0.5)
    trail = max(1, int(round(TRAIL_SECONDS / s.dt)))

    fig = Figure(figsize=(7, 7))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x_1 (m)" if s.p >= 2 else "x (m)")
    ax.set_ylabel("x_2 (m)" if s.p >= 2 else "agent")
    what = " (axes 1, 2)" if s.p == 3 else ""
    ax.set_title(f"{s.name}{what}: dt = {s.dt:g} s, T = {s.duration:g} s", fontsize=10)
    ghost_lines = [ax.plot([], [], color="0.5", lw=6, alpha=0.25)[0] for _ in s.edges]
    edge_lines = [ax.plot([], [], lw=2)[0] for _ in s.edges]
    edge_text = [ax.text(0, 0, "", fontsize=7, ha="center", va="center") for _ in s.edges]
    trails = [ax.plot([], [], color=f"C{i % 10}", lw=0.8, alpha=0.5)[0] for i in range(s.n)]
    dots = [
        ax.plot([], [], "o", color=f"C{i % 10}", ms=9, mec="k", zorder=5)[0] for i in range(s.n)
    ]
    labels = [ax.text(0, 0, str(i + 1), fontsize=8, zorder=6) for i in range(s.n)]
    clock = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=9)
    ax.legend(
        handles=[
            Line2D([], [], color=FAR, lw=2, label="sign +1 on every axis (too far)"),
            Line2D([], [], color=CLOSE, lw=2, label="sign -1 on every axis (too close)"),
            Line2D([], [], color=MIXED, lw=2, label="mixed signs"),
            Line2D([], [], color="0.5", lw=6, alpha=0.25, label="desired shape (ghost)"),
        ],
        loc="lower right",
        fontsize=7,
    )
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.08, top=0.94)

    writer = FFMpegWriter(fps=fps) if suffix == ".mp4" else PillowWriter(fps=fps)
    path.parent.mkdir(parents=True, exist_ok=True)
    with files.replaced(path) as temporary, writer.saving(fig, str(temporary), DPI):
        for k in index:
            c = centroid[k]
            ax.set_xlim(c[0] - half, c[0] + half)
            ax.set_ylim(c[1] - half, c[1] + half)
            for e, (head, tail) in enumerate(zip(s.heads, s.tails)):
                a, b = pos[k, head], pos[k, tail]
                edge_lines[e].set_data([a[0], b[0]], [a[1], b[1]])
                edge_lines[e].set_color(sign_colour(traj.signs[k, e]))
                edge_text[e].set_position(((a[0] + b[0]) / 2, (a[1] + b[1]) / 2))
                edge_text[e].set_text(sign_text(traj.signs[k, e]))
                ga, gb = ghost[head] + c, ghost[tail] + c
                ghost_lines[e].set_data([ga[0], gb[0]], [ga[1], gb[1]])
            first = max(0, k - trail)
            for i in range(s.n):
                trails[i].set_data(pos[first : k + 1, i, 0], pos[first : k + 1, i, 1])
                dots[i].set_data([pos[k, i, 0]], [pos[k, i, 1]])
                labels[i].set_position((pos[k, i, 0] + 0.04 * half, pos[k, i, 1] + 0.04 * half))
            clock.set_text(f"t = {traj.t[k]:.2f} s   max_k |z~_k| = {error[k]:.3f} m")
            writer.grab_frame()
    return path
