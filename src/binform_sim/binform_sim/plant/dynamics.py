"""The plant simulator's math: agent i's position, velocity error and disturbance exosystem.

    x_i'   = y_i + v^r_i,   y_i = xi_i                       (eqs. a4, a7)
    xi_i'  = f_i(xi_i) + g_i (u_i + d_i),  d_i = Gamma^d_i w^d_i   (eq. d1)
    w^d_i' = Phi^d_i w^d_i                                    (eq. exos.d)

integrated over [t_k, t_k + dt) with the commands u_i, v^r_i held. The linear family is
advanced by the exact zero-order-hold map; the cubic family by classical RK4 substeps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from binform_common.discretize import Array, ZeroOrderHold
from binform_common.exosystem import Exosystem
from binform_common.plant_model import PlantModel


@dataclass(frozen=True)
class PlantState:
    x: Array
    xi: Array
    w: Array


@dataclass
class AgentPlant:
    """One agent's plant with its disturbance, advanced one held-input sample at a time."""

    model: PlantModel
    p: int
    dt: float
    disturbance: Exosystem | None = None  # the matched disturbance of eq. exos.d
    substeps: int = 10
    _zoh: ZeroOrderHold | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        p, r = self.p, self._r
        self._phi = self.disturbance.phi if self.disturbance else np.zeros((0, 0))
        self._gamma = self.disturbance.gamma if self.disturbance else np.zeros((p, 0))
        if self.model.family == "linear":
            n = 2 * p + r
            a = np.zeros((n, n))
            a[:p, p : 2 * p] = np.eye(p)
            a[p : 2 * p, p : 2 * p] = -self.model.a * np.eye(p)
            a[p : 2 * p, 2 * p :] = self.model.b * self._gamma
            a[2 * p :, 2 * p :] = self._phi
            b = np.zeros((n, 2 * p))
            b[p : 2 * p, :p] = self.model.b * np.eye(p)
            b[:p, p:] = np.eye(p)
            self._zoh = ZeroOrderHold.of(a, b, self.dt)

    @property
    def _r(self) -> int:
        return 0 if self.disturbance is None else int(self.disturbance.w0.shape[0])

    def initial_state(self, x0: Array, xi0: Array) -> PlantState:
        w0 = self.disturbance.w0.copy() if self.disturbance else np.zeros(0)
        return PlantState(x=x0.copy(), xi=xi0.copy(), w=w0)

    def disturbance_value(self, state: PlantState) -> Array:
        """d_i = Gamma^d_i w^d_i (zero without a disturbance)."""
        return self._gamma @ state.w

    def _derivative(self, s: Array, u: Array, v_r: Array) -> Array:
        p = self.p
        xi, w = s[p : 2 * p], s[2 * p :]
        return np.concatenate(
            [xi + v_r, self.model.f(xi) + self.model.g * (u + self._gamma @ w), self._phi @ w]
        )

    def step(self, state: PlantState, u: Array, v_r: Array) -> PlantState:
        """State at t_k + dt from the state at t_k with u, v^r held."""
        p = self.p
        s = np.concatenate([state.x, state.xi, state.w])
        if self._zoh is not None:
            s = self._zoh.step(s, np.concatenate([u, v_r]))
        else:
            h = self.dt / self.substeps
            for _ in range(self.substeps):
                k1 = self._derivative(s, u, v_r)
                k2 = self._derivative(s + 0.5 * h * k1, u, v_r)
                k3 = self._derivative(s + 0.5 * h * k2, u, v_r)
                k4 = self._derivative(s + h * k3, u, v_r)
                s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return PlantState(x=s[:p], xi=s[p : 2 * p], w=s[2 * p :])
