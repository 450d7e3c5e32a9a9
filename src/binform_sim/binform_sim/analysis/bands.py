"""How the figures of a large team summarise it: percentile bands over agents or edges, a
fixed sample of them drawn, and the desired shape in O(N + M).

Above :data:`LARGE_AGENTS` agents or :data:`LARGE_EDGES` edges a figure holds no curve and
no legend entry per agent or edge (their drawing cost grows with the team and 1,000 of them
cannot be read); it draws instead, per time bucket, the min-max, the 5-95 % band and the
median over the team, and :data:`SAMPLE` agents' (edges') own curves. Pure numpy.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from binform_sim.scenario import Scenario
from binform_sim.scenario.graph import Edge, spanning_tree

Array = NDArray[np.float64]

LARGE_AGENTS = 20  # above this many agents (or LARGE_EDGES edges) a team is summarised
LARGE_EDGES = 40
SAMPLE = 10  # agents (edges) drawn one by one in a large team's figure
PERCENTILES = (0.0, 5.0, 50.0, 95.0, 100.0)  # the rows of percentile_bands
BAND_BUCKETS = 1000  # time buckets of a band: ~1 per pixel column of a 10 in figure


def large_team(agents: int, edges: int) -> bool:
    """True when the figures (and the report's per-edge lines) summarise the team instead
    of showing each agent and edge."""
    return agents > LARGE_AGENTS or edges > LARGE_EDGES


def is_large(s: Scenario) -> bool:
    """:func:`large_team` of a scenario."""
    return large_team(s.n, s.m)


def spread(values: Sequence[float]) -> str:
    """'min 0.047, median 0.61, 95 % 1.4, max 1.9 over 1998': a long per-entity list in a
    line of a report."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return "none"
    lo, mid, high, top = np.percentile(v, [0, 50, 95, 100])
    return f"min {lo:.3g}, median {mid:.3g}, 95 % {high:.3g}, max {top:.3g} over {v.size}"


def sample_indices(count: int, k: int = SAMPLE, include: int | None = None) -> list[int]:
    """``min(k, count)`` 0-based indices spread evenly over ``range(count)``, first and last
    included, in order; ``include`` (e.g. the leader) replaces the nearest of them."""
    if count <= k:
        return list(range(count))
    chosen = [int(v) for v in np.linspace(0, count - 1, k).round()]
    if include is not None and include not in chosen:
        nearest = int(np.argmin([abs(c - include) for c in chosen]))
        chosen[nearest] = include
    return sorted(chosen)


def percentile_bands(t: Array, y: Array, buckets: int = BAND_BUCKETS) -> tuple[Array, Array]:
    """(times (B,), bands (5, B)) of ``y`` (samples, E): per bucket of consecutive samples,
    the :data:`PERCENTILES` (min, 5 %, median, 95 %, max) of every value of every entity in
    it (one bucket per sample when there are at most ``buckets`` samples; the last bucket
    may be shorter), at the bucket's mean time. Entities whose values are all NaN (no such
    signal) are left out; E = 0 gives NaN bands."""
    y = np.asarray(y, dtype=float).reshape(y.shape[0], -1)
    y = y[:, ~np.all(np.isnan(y), axis=0)]
    n = t.shape[0]
    size = max(1, -(-n // buckets))
    starts = np.arange(0, n, size)
    times = np.add.reduceat(np.asarray(t, dtype=float), starts) / np.diff(np.append(starts, n))
    if y.shape[1] == 0:
        return times, np.full((len(PERCENTILES), starts.size), np.nan)
    quantile = np.nanpercentile if np.isnan(y).any() else np.percentile
    full = n // size
    parts = [quantile(y[: full * size].reshape(full, -1), PERCENTILES, axis=1)]
    if full * size < n:  # the short last bucket
        parts.append(quantile(y[full * size :].ravel(), PERCENTILES)[:, None])
    return times, np.asarray(np.concatenate(parts, axis=1), dtype=float)


def tree_positions(n_agents: int, edges: Sequence[Edge], z_star: Array) -> Array:
    """Positions x* (N, p) with x*_head - x*_tail = z*_k along a BFS spanning tree and
    centroid 0, in O(N + M): for a feasible z* (validated) on a connected graph the
    positions :func:`binform_sim.scenario.graph.desired_positions` solves for by least
    squares, without its dense N x M incidence matrix."""
    z = np.asarray(z_star, dtype=float)
    parent = spanning_tree(n_agents, list(edges))
    x = np.zeros((n_agents + 1, z.shape[1]))
    for agent, (above, k) in parent.items():  # BFS order: a parent before its children
        if k >= 0:
            x[agent] = x[above] + z[k] if edges[k][0] == agent else x[above] - z[k]
    x = x[1:]
    return np.asarray(x - x.mean(axis=0), dtype=float)
