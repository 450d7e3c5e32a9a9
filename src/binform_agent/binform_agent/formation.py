"""The binary formation law: u^_i = -sum_k b_ik sign(z_k - z_k*)  (eq. b1, eq. u).

Every term b_ik s_k is -1, 0 or +1, so each partial sum is an exact small integer: the sum is
exact whatever its order. It is still taken in edge order from +0.0 (kernels.sums_by_owner),
for one agent (its node) and for the whole team (the reference run) alike.
"""

from __future__ import annotations

import numpy as np

from binform_common.discretize import Array
from binform_common.kernels import Index, sums_by_owner


def formation_inputs(owner: Index, terms: Array, agents: int) -> Array:
    """u^ (agents, p) from the (agent, edge) pairs in edge order: each pair's agent
    ``owner`` (P,) and its term b_ik s_k, axis by axis (p, P)."""
    return -sums_by_owner(owner, terms, agents)


def edge_terms(signs: Array) -> Array:
    """The terms b_ik s_k of every edge's head (b = +1) then tail (b = -1), in edge order,
    axis by axis (p, 2M), from the signs (M, p): exactly +s_k and -s_k."""
    m, p = signs.shape
    terms = np.empty((p, m, 2))
    along = signs.T
    terms[:, :, 0] = along
    np.negative(along, out=terms[:, :, 1])
    return terms.reshape(p, 2 * m)


def formation_input(incidence: Array, signs: Array) -> Array:
    """u^_i from agent i's incidence entries b_ik (n_i,) and its edges' signs (n_i, p)."""
    owner = np.zeros(incidence.shape[0], dtype=np.intp)
    own: Array = formation_inputs(owner, (incidence[:, None] * signs).T, 1)[0]
    return own
