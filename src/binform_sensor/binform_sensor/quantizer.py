"""The coarse sensor's law: one bit per axis of each edge's relative-position error.

z_k = x_head(k) - x_tail(k)                       (eq. a8, z = (B^T (x) I_p) x)
s_k = sign(z_k - z_k*),  sign(0) = +1              (eq. b1 and the sign definition below it)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Ends = Sequence[int] | NDArray[np.intp]
"""0-based agent indices of the edges' heads or tails, one per edge."""


def binary_sign(values: Array) -> Array:
    """Elementwise sign with sign(0) = +1: exactly +1.0 or -1.0."""
    return np.where(values >= 0.0, 1.0, -1.0)


def relative_positions(positions: Array, heads: Ends, tails: Ends) -> Array:
    """z (M, p) from positions x (N, p) and 0-based edge ends: z_k = x_head - x_tail
    (``take``: the same rows as indexing, several times faster for many edges)."""
    heads = np.asarray(heads, dtype=np.intp)
    return np.take(positions, heads, axis=0) - np.take(
        positions, np.asarray(tails, dtype=np.intp), axis=0
    )


def edge_errors(positions: Array, heads: Ends, tails: Ends, z_star: Array) -> Array:
    """z~ = z - z* of every edge, (M, p): what the sensing models quantize."""
    return relative_positions(positions, heads, tails) - z_star
