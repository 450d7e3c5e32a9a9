"""The binary formation law: u^_i = -sum_k b_ik sign(z_k - z_k*)  (eq. b1, eq. u)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def formation_input(incidence: Array, signs: Array) -> Array:
    """u^_i from agent i's incidence entries b_ik (n_i,) and its edges' signs (n_i, p)."""
    return -(incidence @ signs)
