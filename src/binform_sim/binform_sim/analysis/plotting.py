"""What the figures share (matplotlib, Agg): decimation of long runs (min/max envelopes, a
stride for positions), colours and labels of agents and edges, titles, and saving a PNG."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # before anything imports pyplot: no display here

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from binform_common import files
from binform_sim.scenario import Scenario
from binform_sim.scenario.paper_results import covering

Array = NDArray[np.float64]


BUCKETS = 2000  # envelope buckets per curve: ~2 per pixel column of a 10 in figure
MAX_PATH_POINTS = 5000  # stride-decimated points per position trace
DPI = 110
ZOOM_SECONDS = 1.0  # the zoom column of the switching figure: the last second
AXES = "xyz"
STYLES = ("-", "--", ":", "-.")


def envelope(t: Array, y: Array, buckets: int = BUCKETS) -> tuple[Array, Array]:
    """Min/max decimation of one signal: per bucket of consecutive samples, its minimum and
    maximum in time order. Plotted as a line, a chattering signal stays a filled band."""
    n = t.shape[0]
    if n <= 2 * buckets:
        return t, y
    size = -(-n // buckets)
    count = -(-n // size)
    pad = count * size - n
    if pad:
        t = np.concatenate([t, np.full(pad, t[-1])])
        y = np.concatenate([y, np.full(pad, y[-1])])
    tb, yb = t.reshape(count, size), y.reshape(count, size)
    finite = np.isfinite(yb)
    lo = np.where(finite, yb, np.inf).argmin(axis=1)
    hi = np.where(finite, yb, -np.inf).argmax(axis=1)
    order = np.stack([np.minimum(lo, hi), np.maximum(lo, hi)], axis=1)
    rows = np.arange(count)[:, None]
    return tb[rows, order].ravel(), yb[rows, order].ravel()


def upper_envelope(t: Array, y: Array, buckets: int = BUCKETS) -> tuple[Array, Array]:
    """Per-bucket maximum only (for overlays of several chattering curves)."""
    n = t.shape[0]
    if n <= buckets:
        return t, y
    size = -(-n // buckets)
    count = n // size
    yb = y[: count * size].reshape(count, size)
    tb = t[: count * size].reshape(count, size)
    peak = np.where(np.isfinite(yb), yb, -np.inf).argmax(axis=1)
    rows = np.arange(count)
    return tb[rows, peak], yb[rows, peak]


def stride(n: int, max_points: int = MAX_PATH_POINTS) -> NDArray[np.intp]:
    """Indices of at most ~max_points evenly spaced samples, the last one included."""
    step = max(1, -(-n // max_points))
    idx = np.arange(0, n, step)
    return idx if idx[-1] == n - 1 else np.append(idx, n - 1)


def band(ax: Axes, t: Array, y: Array, **style: Any) -> None:
    te, ye = envelope(t, y)
    ax.plot(te, ye, lw=0.8, **style)


def tail_window(t: Array, seconds: float = ZOOM_SECONDS) -> slice:
    return slice(int(np.searchsorted(t, t[-1] - seconds)), t.size)


def save(fig: Figure, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with files.replaced(path) as temporary:
        fig.savefig(temporary, dpi=DPI)
    return path


def agent_color(i: int) -> str:
    return f"C{i % 10}"


def edge_color(k: int) -> tuple[float, ...]:
    return matplotlib.colormaps["Dark2"](k % 8)


def edge_label(s: Scenario, k: int) -> str:
    head, tail = s.edges[k]
    return rf"$\tilde z_{{{k + 1}}}$ (x{head} - x{tail})"


def title(s: Scenario, name: str, what: str, like: str) -> str:
    """'Paper Fig. N [label]: what' where the run is the paper's, else 'As paper Fig. ...'."""
    fig = covering(s).paper_figures.get(name)
    head = f"Paper {fig}" if fig else f"Like paper {like} (shown there for another run)"
    return f"{head}: {what}\n{s.name} (dt = {s.dt:g} s, T = {s.duration:g} s)"


def draw_formation(ax: Axes, s: Scenario, pos: Array, **style: Any) -> None:
    for head, tail in zip(s.heads, s.tails):
        a, b = pos[head], pos[tail]
        ax.plot([a[0], b[0]], [a[1], b[1]], **style)
