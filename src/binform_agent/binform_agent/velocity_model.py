"""Reference velocity of one agent: known exosystem (leader) or internal model (follower).

Exosystem (eq. exosv):    w' = Phi w,                v* = Gamma^v w.
Internal model (eq. imv): eta' = Phi eta + G u~_i,   v^r_i = Gamma^v eta,  u~_i = u^_i (eq. controlwd).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from binform_agent.discretize import ZeroOrderHold

Array = NDArray[np.float64]


@dataclass(frozen=True)
class KnownVelocity:
    """An agent that knows v*: it runs its own copy of the exosystem (leader, or Prop. 1)."""

    phi: Array
    gamma: Array
    w0: Array

    def discretize(self, dt: float) -> ZeroOrderHold:
        return ZeroOrderHold.of(self.phi, np.zeros((self.phi.shape[0], 1)), dt)


@dataclass(frozen=True)
class InternalModelVelocity:
    """A follower's internal model of the exosystem (eq. imv), driven by u^_i."""

    phi: Array
    gamma: Array
    g: Array
    eta0: Array

    def discretize(self, dt: float) -> ZeroOrderHold:
        return ZeroOrderHold.of(self.phi, self.g, dt)


VelocitySource = KnownVelocity | InternalModelVelocity
