"""Disturbance internal models of one agent.

Prop. 3 (eq. im.d with u_check = h(xi), eq. control.d):
    theta' = Phi^d theta + G^d y,      d^ = Gamma^d theta,      u = u^ - d^.

Sec. 5 observer-based design (eq. im.d2 and the observer below it):
    xi^'   = f(y) + g (u + Gamma^d theta) + H (y - xi^)
    theta' = Phi^d theta + G^d (y - xi^),                     u = u^ - Gamma^d theta.
The observer sees the applied input u, so g (u + Gamma^d theta) = g u^ (erratum 3: the
printed "rephrased" controller adds Gamma^d theta a second time).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from binform_agent.discretize import ZeroOrderHold
from binform_agent.plant_model import PlantModel

Array = NDArray[np.float64]


@dataclass(frozen=True)
class DisturbanceModel:
    """Internal model of the disturbance exosystem (Phi^d_i, Gamma^d_i) with gain G^d_i."""

    phi: Array
    gamma: Array
    g: Array
    theta0: Array

    def estimate(self, theta: Array) -> Array:
        """d^_i = Gamma^d_i theta_i."""
        return self.gamma @ theta

    def discretize(self, dt: float) -> ZeroOrderHold:
        """theta_{k+1} from theta_k and the held measurement y_k (Prop. 3)."""
        return ZeroOrderHold.of(self.phi, self.g, dt)


@dataclass(frozen=True)
class ObserverModel:
    """The Sec. 5 observer: the disturbance model plus the gain H_i and the agent's own plant."""

    disturbance: DisturbanceModel
    h: Array
    plant: PlantModel
    xi_hat0: Array

    def error_matrix(self) -> Array:
        """Matrix of the estimation error system (eq. est.err.var), state (xi~, theta~)."""
        p, r = self.disturbance.gamma.shape
        top = np.hstack([-self.h, -self.plant.g * self.disturbance.gamma])
        bottom = np.hstack([self.disturbance.g, self.disturbance.phi])
        return np.vstack([top, bottom]).reshape(p + r, p + r)

    def discretize(self, dt: float) -> ZeroOrderHold:
        """(xi^, theta)_{k+1} from (xi^, theta)_k and the held inputs (f(y_k), y_k, u_k)."""
        p, r = self.disturbance.gamma.shape
        g = self.plant.g
        a = np.block([[-self.h, g * self.disturbance.gamma],
                      [-self.disturbance.g, self.disturbance.phi]])
        b = np.block([[np.eye(p), self.h, g * np.eye(p)],
                      [np.zeros((r, p)), self.disturbance.g, np.zeros((r, p))]])
        return ZeroOrderHold.of(a, b, dt)
