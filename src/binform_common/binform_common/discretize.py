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

Array = NDArray[np.float64]


def dot(a: Array, b: Array) -> Array:
    """a @ b for a matrix and a vector (either way round): ``ndarray.dot`` makes the same BLAS
    call as ``@``, to the same digits, at half its cost on arrays as small as these, where
    the call is most of the work of a step. Every product of the control loop uses it."""
    product: Array = a.dot(b)
    return product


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
        """Discretize via the exponential of the augmented matrix [[A, B], [0, 0]] dt."""
        a = np.atleast_2d(np.asarray(a, dtype=float))
        b = np.asarray(b, dtype=float).reshape(a.shape[0], -1)
        n, m = b.shape
        augmented = np.zeros((n + m, n + m))
        augmented[:n, :n] = a
        augmented[:n, n:] = b
        phi = expm(augmented * dt)
        return cls(ad=phi[:n, :n].copy(), bd=phi[:n, n:].copy())

    def step(self, x: Array, u: Array) -> Array:
        """One sample period."""
        return dot(self.ad, x) + dot(self.bd, u)
