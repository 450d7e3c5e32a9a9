"""Exact discretization of linear systems driven by inputs held over one sample period.

Every linear state in the loop (the internal models, the observer, the exosystems and the
linear plants) is advanced with the zero-order-hold map of this module, so a digital
implementation reproduces the continuous-time system exactly at the sampling instants for
inputs held over [t_k, t_k + dt).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from binform_common.kernels import Product, times

Array = NDArray[np.float64]


_MAPS: dict[tuple[bytes, bytes, tuple[int, ...], tuple[int, ...], float], ZeroOrderHold] = {}
_MAPS_KEPT = 4096  # distinct (A, B, dt) kept: a team of identical agents discretizes once


def expm(a: Array) -> Array:
    """Matrix exponential by scaling and squaring of a degree-18 Taylor polynomial.

    Accurate to machine precision for the small, well-scaled matrices this project uses;
    numpy-only so that no SciPy is needed.
    """
    a = np.asarray(a, dtype=float)
    norm = float(np.max(np.sum(np.abs(a), axis=1))) if a.size else 0.0
    squarings = max(0, int(np.ceil(np.log2(norm / 0.25)))) if norm > 0.25 else 0
    scaled = a / (2.0**squarings)
    result = np.eye(a.shape[0])
    term = np.eye(a.shape[0])
    for order in range(1, 19):
        term = term @ scaled / order
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


@dataclass(frozen=True)
class ZeroOrderHold:
    """x_{k+1} = Ad x_k + Bd u_k: the exact sampled map of xdot = A x + B u, u held."""

    ad: Array
    bd: Array

    @classmethod
    def of(cls, a: Array, b: Array, dt: float) -> ZeroOrderHold:
        """Discretize via the exponential of the augmented matrix [[A, B], [0, 0]] dt (once
        per distinct A, B and dt: the same matrices give the same map)."""
        a = np.atleast_2d(np.asarray(a, dtype=float))
        b = np.asarray(b, dtype=float).reshape(a.shape[0], -1)
        key = (a.tobytes(), b.tobytes(), a.shape, b.shape, float(dt))
        known = _MAPS.get(key)
        if known is not None:
            return known
        n, m = b.shape
        augmented = np.zeros((n + m, n + m))
        augmented[:n, :n] = a
        augmented[:n, n:] = b
        phi = expm(augmented * dt)
        made = cls(ad=phi[:n, :n].copy(), bd=phi[:n, n:].copy())
        made.ad.flags.writeable = made.bd.flags.writeable = False  # shared between callers
        if len(_MAPS) < _MAPS_KEPT:
            _MAPS[key] = made
        return made

    def step(self, x: Array, u: Array) -> Array:
        """One sample period: Ad x + Bd u as the kernels compute it (binform_common.kernels),
        x then u, term by term."""
        both = np.concatenate([self.ad, self.bd], axis=1)
        return times(Product.of([both]), np.concatenate([x, u]))
