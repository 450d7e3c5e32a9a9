"""The binary formation law: u^_i = -sum_k b_ik sign(z_k - z_k*)  (eq. b1, eq. u)."""

from __future__ import annotations

from binform_common.discretize import Array, dot


def formation_input(incidence: Array, signs: Array) -> Array:
    """u^_i from agent i's incidence entries b_ik (n_i,) and its edges' signs (n_i, p)."""
    return -dot(incidence, signs)
