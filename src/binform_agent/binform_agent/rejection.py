"""Disturbance-rejection strategies of one agent: what it adds to u^ against d_i.

None (Props. 1-2):  u = u^.

Prop. 3 internal model (eq. im.d with u_check = h(xi), eq. control.d):
    theta' = Phi^d theta + G^d y,      d^ = Gamma^d theta,      u = u^ - d^.

Sec. 5 observer-based design (eq. im.d2 and the observer below it):
    xi^'   = f(y) + g (u + Gamma^d theta) + H (y - xi^)
    theta' = Phi^d theta + G^d (y - xi^),                     u = u^ - Gamma^d theta.
The observer sees the applied input u, so g (u + Gamma^d theta) = g u^ (erratum 3: the
printed "rephrased" controller adds Gamma^d theta a second time).

Each strategy owns its initial state, the layout of its states on /agent_i/controller_state
and, for the batched kernels of :mod:`binform_agent.batch`, its states packed in one vector,
the inputs its exact zero-order-hold map is driven by, that map and the matrix of its
estimate d^ on the packed states; nothing else works them out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from binform_common.discretize import Array, ZeroOrderHold
from binform_common.exosystem import InternalModel
from binform_common.plant_model import PlantModel

Variant = Literal["plain", "internal_model", "observer"]
VARIANTS: tuple[Variant, ...] = ("plain", "internal_model", "observer")

RejectionState = dict[str, Array]
"""A strategy's states by label ("theta", "xi_hat"), in the order of its layout."""
Inputs = Literal["none", "y", "f_y_u"]
"""What drives a strategy's map: nothing, y_k (Prop. 3), or (f(y_k), y_k, u_k) (Sec. 5)."""


@dataclass(frozen=True)
class NoRejection:
    """The plain controller of Props. 1-2: no disturbance model, u = u^."""

    variant: ClassVar[Variant] = "plain"

    def layout(self) -> tuple[tuple[str, int], ...]:
        return ()

    def initial_state(self) -> RejectionState:
        return {}

    inputs: ClassVar[Inputs] = "none"

    def packed(self, p: int) -> int:
        return 0

    def unpack(self, packed: Array) -> RejectionState:
        return {}

    def estimator(self, p: int) -> Array | None:
        return None

    def discretize(self, dt: float, p: int) -> ZeroOrderHold:
        return ZeroOrderHold(ad=np.zeros((0, 0)), bd=np.zeros((0, 0)))


@dataclass(frozen=True)
class InternalModelRejection:
    """Prop. 3: the internal model (Phi^d_i, Gamma^d_i, G^d_i) driven by y_i."""

    model: InternalModel
    variant: ClassVar[Variant] = "internal_model"

    def layout(self) -> tuple[tuple[str, int], ...]:
        return (("theta", self.model.size),)

    def initial_state(self) -> RejectionState:
        return {"theta": self.model.s0.copy()}

    inputs: ClassVar[Inputs] = "y"

    def packed(self, p: int) -> int:
        return self.model.size

    def unpack(self, packed: Array) -> RejectionState:
        return {"theta": packed}

    def estimator(self, p: int) -> Array | None:
        """d^_i = Gamma^d_i theta_i on the packed states."""
        return self.model.gamma

    def discretize(self, dt: float, p: int) -> ZeroOrderHold:
        """theta_{k+1} from theta_k and the held measurement y_k."""
        return self.model.discretize(dt)


@dataclass(frozen=True)
class ObserverRejection:
    """The Sec. 5 observer: the disturbance model plus the gain H_i and the agent's own plant."""

    model: InternalModel
    h: Array
    plant: PlantModel
    xi_hat0: Array
    variant: ClassVar[Variant] = "observer"

    @property
    def p(self) -> int:
        return int(self.xi_hat0.shape[0])

    def layout(self) -> tuple[tuple[str, int], ...]:
        return (("theta", self.model.size), ("xi_hat", self.p))

    def initial_state(self) -> RejectionState:
        return {"theta": self.model.s0.copy(), "xi_hat": self.xi_hat0.copy()}

    inputs: ClassVar[Inputs] = "f_y_u"

    def packed(self, p: int) -> int:
        """(xi^, theta), the order of the joint map."""
        return p + self.model.size

    def unpack(self, packed: Array) -> RejectionState:
        return {"theta": packed[self.p :], "xi_hat": packed[: self.p]}

    def estimator(self, p: int) -> Array | None:
        """d^_i = Gamma^d_i theta_i on the packed states (xi^, theta)."""
        return np.hstack([np.zeros((p, p)), self.model.gamma])

    def error_matrix(self) -> Array:
        """Matrix of the estimation error system (eq. est.err.var), state (xi~, theta~)."""
        p, r = self.model.gamma.shape
        top = np.hstack([-self.h, -self.plant.g * self.model.gamma])
        bottom = np.hstack([self.model.g, self.model.phi])
        return np.vstack([top, bottom]).reshape(p + r, p + r)

    def joint_map(self, dt: float) -> ZeroOrderHold:
        """(xi^, theta)_{k+1} from (xi^, theta)_k and the held inputs (f(y_k), y_k, u_k)."""
        p, r = self.model.gamma.shape
        g, model = self.plant.g, self.model
        a = np.block([[-self.h, g * model.gamma], [-model.g, model.phi]])
        b = np.block(
            [[np.eye(p), self.h, g * np.eye(p)], [np.zeros((r, p)), model.g, np.zeros((r, p))]]
        )
        return ZeroOrderHold.of(a, b, dt)

    def discretize(self, dt: float, p: int) -> ZeroOrderHold:
        return self.joint_map(dt)


Rejection = NoRejection | InternalModelRejection | ObserverRejection
