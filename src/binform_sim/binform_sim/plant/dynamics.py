"""The plant simulator's math: agent i's position, velocity error and disturbance exosystem.

    x_i'   = y_i + v^r_i,   y_i = xi_i                       (eqs. a4, a7)
    xi_i'  = f_i(xi_i) + g_i (u_i + d_i),  d_i = Gamma^d_i w^d_i   (eq. d1)
    w^d_i' = Phi^d_i w^d_i                                    (eq. exos.d)

integrated over [t_k, t_k + dt) with the commands u_i, v^r_i held. The linear family is
advanced by the exact zero-order-hold map; the cubic family by classical RK4 substeps, as
many as the accuracy bound :func:`rk4_substeps` asks for at each step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from binform_common.discretize import Array, ZeroOrderHold, dot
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
    substeps: int | None = None  # RK4 substeps of the cubic family; None: rk4_substeps()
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

    def rate_bound(self, xi: Array) -> float:
        """|eigenvalue| bound of the dynamics at xi: the drift's slope a + 3 c |xi|^2 and the
        disturbance exosystem's frequencies (a skew Phi: its largest absolute row sum)."""
        drift = self.model.a + 3.0 * self.model.c * float(np.max(xi**2, initial=0.0))
        return max(drift, float(np.abs(self._phi).sum(axis=1).max(initial=0.0)))

    def initial_state(self, x0: Array, xi0: Array) -> PlantState:
        w0 = self.disturbance.w0.copy() if self.disturbance else np.zeros(0)
        return PlantState(x=x0.copy(), xi=xi0.copy(), w=w0)

    def disturbance_value(self, state: PlantState) -> Array:
        """d_i = Gamma^d_i w^d_i (zero without a disturbance)."""
        return dot(self._gamma, state.w)

    def _derivative(self, s: Array, u: Array, v_r: Array) -> Array:
        p = self.p
        xi, w = s[p : 2 * p], s[2 * p :]
        return np.concatenate(
            [
                xi + v_r,
                self.model.f(xi) + self.model.g * (u + dot(self._gamma, w)),
                dot(self._phi, w),
            ]
        )

    def step(self, state: PlantState, u: Array, v_r: Array) -> PlantState:
        """State at t_k + dt from the state at t_k with u, v^r held."""
        p = self.p
        s = np.concatenate([state.x, state.xi, state.w])
        if self._zoh is not None:
            s = self._zoh.step(s, np.concatenate([u, v_r]))
        else:
            n = self.substeps or rk4_substeps(self.rate_bound(state.xi), self.dt)
            h = self.dt / n
            for _ in range(n):
                k1 = self._derivative(s, u, v_r)
                k2 = self._derivative(s + 0.5 * h * k1, u, v_r)
                k3 = self._derivative(s + 0.5 * h * k2, u, v_r)
                k4 = self._derivative(s + h * k3, u, v_r)
                s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return PlantState(x=s[:p], xi=s[p : 2 * p], w=s[2 * p :])


RK4_STEP = 0.05  # largest rate x substep: RK4's local error is about (rate h)^5 / 120 = 3e-9


MAX_RUN_SUBSTEPS = 10_000  # beyond it a state diverges (validation refuses > 1000: horizon.py)


def rk4_substeps(rate: float, dt: float) -> int:
    """The fewest RK4 substeps of dt with rate * (dt / n) <= RK4_STEP, at most
    MAX_RUN_SUBSTEPS; 1 for a state that is no longer finite (the run reports it)."""
    if not math.isfinite(rate):
        return 1
    return max(1, min(MAX_RUN_SUBSTEPS, math.ceil(rate * dt / RK4_STEP)))


def step_all(
    plants: list[AgentPlant], states: list[PlantState], us: list[Array], v_rs: list[Array]
) -> list[PlantState]:
    """Every agent's plant over one held-input sample: the linear ones by their exact maps,
    the cubic ones together, one vectorized RK4 per group of equal disturbance size (the
    same arithmetic as :meth:`AgentPlant.step`, elementwise, for all agents at once)."""
    out = list(states)
    groups: dict[tuple[int, int], list[int]] = {}
    for i, plant in enumerate(plants):
        if plant._zoh is not None:
            out[i] = plant.step(states[i], us[i], v_rs[i])
        else:
            n = plant.substeps or rk4_substeps(plant.rate_bound(states[i].xi), plant.dt)
            groups.setdefault((plant._r, n), []).append(i)
    for (r, substeps), members in groups.items():
        _rk4_group(plants, states, us, v_rs, members, r, substeps, out)
    return out


def _rk4_group(
    plants: list[AgentPlant],
    states: list[PlantState],
    us: list[Array],
    v_rs: list[Array],
    members: list[int],
    r: int,
    substeps: int,
    out: list[PlantState],
) -> None:
    first = plants[members[0]]
    p, h = first.p, first.dt / substeps
    a = np.array([[plants[i].model.a] for i in members])
    c = np.array([[plants[i].model.c] for i in members])
    g = np.array([[plants[i].model.g] for i in members])
    gamma = np.array([plants[i]._gamma for i in members])
    phi = np.array([plants[i]._phi for i in members])
    u = np.array([us[i] for i in members])
    v_r = np.array([v_rs[i] for i in members])
    s = np.array([np.concatenate([states[i].x, states[i].xi, states[i].w]) for i in members])

    def derivative(s: Array) -> Array:
        xi, w = s[:, p : 2 * p], s[:, 2 * p :]
        d = np.einsum("gij,gj->gi", gamma, w) if r else np.zeros_like(xi)
        drift = -a * xi - c * xi**3  # PlantModel.f of the cubic family, row by row
        return np.concatenate(
            [xi + v_r, drift + g * (u + d), np.einsum("gij,gj->gi", phi, w)], axis=1
        )

    for _ in range(substeps):
        k1 = derivative(s)
        k2 = derivative(s + 0.5 * h * k1)
        k3 = derivative(s + 0.5 * h * k2)
        k4 = derivative(s + h * k3)
        s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    for row, i in enumerate(members):
        out[i] = PlantState(
            x=s[row, :p].copy(), xi=s[row, p : 2 * p].copy(), w=s[row, 2 * p :].copy()
        )
