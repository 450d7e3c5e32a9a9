"""Exosystems and their internal models: the linear signal generators of the paper.

An exosystem (eqs. exosv, exos.d) generates a signal from its state alone,

    w' = Phi w,        output Gamma w;

an internal model (eqs. imv, im.d) is a copy of it driven by a correction input e,

    s' = Phi s + G e,  estimate Gamma s.

The reference velocity v* (Phi^v, Gamma^v), each agent's matched disturbance d_i
(Phi^d_i, Gamma^d_i) and the models the agents run of both are all one of these two.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from binform_common.discretize import Array, ZeroOrderHold
from binform_common.kernels import Product, times


@dataclass(frozen=True)
class Exosystem:
    """w' = Phi w with output Gamma w, started at w0."""

    phi: Array
    gamma: Array
    w0: Array

    @property
    def size(self) -> int:
        """Dimension of the state w."""
        return int(self.w0.shape[0])

    def output(self, w: Array) -> Array:
        """Gamma w: v* = Gamma^v w^v (eq. exosv) or d_i = Gamma^d_i w^d_i (eq. exos.d)."""
        return times(Product.of([self.gamma]), w)

    def outputs(self, w: Array) -> Array:
        """Gamma w_k of every row of ``w`` (samples, q): each row as :meth:`output` of it."""
        return Product.of([self.gamma]).times(w)

    def discretize(self, dt: float) -> ZeroOrderHold:
        """w_{k+1} = Ad w_k (an exosystem has no input; Bd is one zero column)."""
        return ZeroOrderHold.of(self.phi, np.zeros((self.size, 1)), dt)


@dataclass(frozen=True)
class InternalModel:
    """s' = Phi s + G e with estimate Gamma s, started at s0: a copy of an exosystem."""

    phi: Array
    gamma: Array
    g: Array
    s0: Array

    @classmethod
    def of(cls, exosystem: Exosystem, g: Array, s0: Array) -> InternalModel:
        """The internal model of ``exosystem`` with gain G and initial state s0."""
        return cls(phi=exosystem.phi, gamma=exosystem.gamma, g=g, s0=s0)

    @property
    def size(self) -> int:
        return int(self.s0.shape[0])

    def estimate(self, s: Array) -> Array:
        """Gamma s: v^r_i = Gamma^v eta_i (eq. imv) or d^_i = Gamma^d_i theta_i (eq. control.d)."""
        return times(Product.of([self.gamma]), s)

    def discretize(self, dt: float) -> ZeroOrderHold:
        """s_{k+1} = Ad s_k + Bd e_k for the correction e held over one step."""
        return ZeroOrderHold.of(self.phi, self.g, dt)


def orbit(ad: Array, w0: Array, samples: int) -> Array:
    """w_k = Ad w_{k-1} for k < samples, stepped one sample at a time by the kernels, as the
    reference run and a bag's reader both compute v*'s exosystem (the same bits)."""
    out = np.empty((samples, w0.shape[0]))
    step = Product.of([ad])
    w = out[0] = w0
    for k in range(1, samples):
        w = out[k] = step.times(w[None])[0]
    return out


def orbit_by_doubling(ad: Array, w0: Array, samples: int) -> Array:
    """w_k = Ad^k w0 for k < samples, by doubling: log2(samples) matrix products instead of
    one Python step per sample (agrees with the step-by-step recurrence to rounding)."""
    out = np.empty((samples, w0.shape[0]))
    out[0] = w0
    filled, power = 1, ad
    while filled < samples:
        count = min(filled, samples - filled)
        out[filled : filled + count] = out[:count] @ power.T
        filled += count
        power = power @ power
    return out
