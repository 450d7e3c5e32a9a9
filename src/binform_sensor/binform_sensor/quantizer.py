"""The coarse sensor's law: one bit per axis of each edge's relative-position error.

z_k = x_head(k) - x_tail(k)                       (eq. a8, z = (B^T (x) I_p) x)
s_k = sign(z_k - z_k*),  sign(0) = +1              (eq. b1 and the sign definition below it)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def binary_sign(values: Array) -> Array:
    """Elementwise sign with sign(0) = +1: exactly +1.0 or -1.0."""
    return np.where(values >= 0.0, 1.0, -1.0)


def relative_positions(positions: Array, heads: Sequence[int], tails: Sequence[int]) -> Array:
    """z (M, p) from positions x (N, p) and 0-based edge ends: z_k = x_head - x_tail."""
    return positions[list(heads)] - positions[list(tails)]


def edge_errors(
    positions: Array, heads: Sequence[int], tails: Sequence[int], z_star: Array
) -> Array:
    """z~ = z - z* of every edge, (M, p): what the sensing models quantize."""
    return relative_positions(positions, heads, tails) - z_star


def edge_signs(
    positions: Array, heads: Sequence[int], tails: Sequence[int], z_star: Array
) -> Array:
    """The binary measurement of every edge, (M, p) entries in {-1, +1}."""
    return binary_sign(edge_errors(positions, heads, tails, z_star))
