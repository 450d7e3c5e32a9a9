"""The coarse sensor's law: one bit per axis of each edge's relative-position error.

z_k = x_head(k) - x_tail(k)                       (eq. a8, z = (B^T (x) I_p) x)
s_k = sign(z_k - z_k*),  sign(0) = +1              (eq. b1 and the sign definition below it)
e = max_k |z_k - z_k*|                             (the formation error, Euclidean per edge)

The one home of the edge geometry: every node, the reference run, the bag reader, the view
and the analysis take z and z~ from here, with the edges' ends as 0-based index arrays
(:func:`edge_ends`; ``Scenario.heads``/``Scenario.tails``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Ends = Sequence[int] | NDArray[np.intp]
"""0-based agent indices of the edges' heads or tails, one per edge."""
Ends0 = NDArray[np.intp]


def edge_ends(heads: Sequence[int], tails: Sequence[int]) -> tuple[Ends0, Ends0]:
    """The 0-based index arrays of edges written with 1-based agents (as scenarios and
    parameters write them): edge k = (heads[k], tails[k])."""
    return (
        np.asarray(heads, dtype=np.intp).reshape(-1) - 1,
        np.asarray(tails, dtype=np.intp).reshape(-1) - 1,
    )


def binary_sign(values: Array) -> Array:
    """Elementwise sign with sign(0) = +1: exactly +1.0 or -1.0."""
    return np.where(values >= 0.0, 1.0, -1.0)


def relative_positions(positions: Array, heads: Ends, tails: Ends) -> Array:
    """z (..., M, p) from positions x (..., N, p) and 0-based edge ends: z_k = x_head - x_tail
    (one instant (N, p): ``take``, the same rows as indexing, several times faster for many
    edges; or a whole run)."""
    h, t = np.asarray(heads, dtype=np.intp), np.asarray(tails, dtype=np.intp)
    if positions.ndim == 2:
        return np.take(positions, h, axis=0) - np.take(positions, t, axis=0)
    return positions[..., h, :] - positions[..., t, :]


def edge_errors(positions: Array, heads: Ends, tails: Ends, z_star: Array) -> Array:
    """z~ = z - z* of every edge, (..., M, p): what the sensing models quantize."""
    return relative_positions(positions, heads, tails) - z_star


def formation_error(z_error: Array) -> Array:
    """e = max_k |z~_k| (Euclidean per edge) of edge errors (..., M, p): shape (...), e.g.
    e(t) of a whole run (K+1, M, p) or e of one instant (M, p); 0 without edges."""
    if z_error.shape[-2] == 0:
        return np.zeros(z_error.shape[:-2])
    return np.asarray(np.max(np.sqrt(np.sum(z_error**2, axis=-1)), axis=-1), dtype=float)
