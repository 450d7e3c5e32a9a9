"""The plant simulator's math: agent i's position, velocity error and disturbance exosystem.

    x_i'   = y_i + v^r_i,   y_i = xi_i                       (eqs. a4, a7)
    xi_i'  = f_i(xi_i) + g_i (u_i + d_i),  d_i = Gamma^d_i w^d_i   (eq. d1)
    w^d_i' = Phi^d_i w^d_i                                    (eq. exos.d)

integrated over [t_k, t_k + dt) with the commands u_i, v^r_i held. The linear family is
advanced by the exact zero-order-hold map; the cubic family by classical RK4 substeps, as
many as the accuracy bound :func:`rk4_substeps` asks for at each step.

The team's plants are stepped as rows of batches (:class:`TeamPlant`: one batch per family,
disturbance size and zero columns of the matrices) with the kernels of
binform_common.kernels, so a plant stepped alone (:meth:`AgentPlant.step`) and as a row of
the team compute the same bits; the plant node and the reference run both step a TeamPlant.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from binform_common.discretize import Array, ZeroOrderHold
from binform_common.exosystem import Exosystem
from binform_common.kernels import Index, Product, pattern, times
from binform_common.plant_model import PlantModel, drift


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
        self._team: TeamPlant | None = None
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

    @property
    def exact_map(self) -> Array | None:
        """[Ad | Bd] of the linear family on (x, xi, w, u, v^r); None for the cubic one."""
        if self._zoh is None:
            return None
        return np.concatenate([self._zoh.ad, self._zoh.bd], axis=1)

    def phi_bound(self) -> float:
        """The disturbance exosystem's frequencies bound (a skew Phi: its largest absolute
        row sum)."""
        return float(np.abs(self._phi).sum(axis=1).max(initial=0.0))

    def rate_bound(self, xi: Array) -> float:
        """|eigenvalue| bound of the dynamics at xi: the drift's slope a + 3 c |xi|^2 and the
        disturbance exosystem's frequencies (:meth:`phi_bound`)."""
        drift_slope = self.model.a + 3.0 * self.model.c * float(np.max(xi * xi, initial=0.0))
        return max(drift_slope, self.phi_bound())

    def initial_state(self, x0: Array, xi0: Array) -> PlantState:
        w0 = self.disturbance.w0.copy() if self.disturbance else np.zeros(0)
        return PlantState(x=x0.copy(), xi=xi0.copy(), w=w0)

    def disturbance_value(self, state: PlantState) -> Array:
        """d_i = Gamma^d_i w^d_i (zero without a disturbance)."""
        return times(Product.of([self._gamma]), state.w)

    def step(self, state: PlantState, u: Array, v_r: Array) -> PlantState:
        """State at t_k + dt from the state at t_k with u, v^r held (a team of one)."""
        if self._team is None:
            self._team = TeamPlant([self])
        team = TeamState(state.x[None], state.xi[None], (state.w[None],))
        after = self._team.step(team, u[None], v_r[None])
        return PlantState(x=after.x[0], xi=after.xi[0], w=after.w[0][0])


RK4_STEP = 0.05  # largest rate x substep: RK4's local error is about (rate h)^5 / 120 = 3e-9


MAX_RUN_SUBSTEPS = 10_000  # beyond it a state diverges (validation refuses > 1000: horizon.py)


def rk4_substeps(rate: float, dt: float) -> int:
    """The fewest RK4 substeps of dt with rate * (dt / n) <= RK4_STEP, at most
    MAX_RUN_SUBSTEPS; 1 for a state that is no longer finite (the run reports it)."""
    if not math.isfinite(rate):
        return 1
    return max(1, min(MAX_RUN_SUBSTEPS, math.ceil(rate * dt / RK4_STEP)))


@dataclass(frozen=True)
class TeamState:
    """Every agent's x and xi (N, p), and each batch's w^d (B, r)."""

    x: Array
    xi: Array
    w: tuple[Array, ...]


def _kind(plant: AgentPlant) -> tuple[object, ...]:
    exact = plant.exact_map
    if exact is not None:
        return ("linear", plant._r, exact.shape, pattern(exact))
    return ("cubic", plant._r, plant.substeps, pattern(plant._gamma), pattern(plant._phi))


class PlantBatch:
    """The plants of one kind (:func:`_kind`), rows in the order of ``index``."""

    def __init__(self, plants: Sequence[AgentPlant], index: Index) -> None:
        first = plants[0]
        self.index, self.p, self.r, self.dt = index, first.p, first._r, first.dt
        exact = [pl.exact_map for pl in plants]
        self.exact = (
            Product.of([m for m in exact if m is not None]) if exact[0] is not None else None
        )
        self.gamma = Product.of([pl._gamma for pl in plants])
        self.phi = Product.of([pl._phi for pl in plants])
        self.a = np.array([[pl.model.a] for pl in plants])
        self.c = np.array([[pl.model.c] for pl in plants])
        self.g = np.array([[pl.model.g] for pl in plants])
        self.bound = np.array([pl.phi_bound() for pl in plants])
        self.substeps = first.substeps

    def step(self, x: Array, xi: Array, w: Array, u: Array, v_r: Array) -> Array:
        """(x, xi, w) of every row at t_k + dt, as one array (B, 2p + r)."""
        if self.exact is not None:
            return self.exact.times(np.concatenate([x, xi, w, u, v_r], axis=1))
        s = np.concatenate([x, xi, w], axis=1)
        if self.substeps:
            return self._rk4(s, u, v_r, self.substeps, None)
        slope = self.a[:, 0] + 3.0 * self.c[:, 0] * np.max(xi * xi, axis=1, initial=0.0)
        rate = np.maximum(slope, self.bound)
        counts = np.maximum(1, np.ceil(rate * self.dt / RK4_STEP)).astype(np.int64)
        if (counts == counts[0]).all():
            return self._rk4(s, u, v_r, int(counts[0]), None)
        out = np.empty_like(s)
        for n in np.unique(counts):
            rows = np.flatnonzero(counts == n)
            out[rows] = self._rk4(s[rows], u[rows], v_r[rows], int(n), rows)
        return out

    def _rk4(self, s: Array, u: Array, v_r: Array, substeps: int, rows: Index | None) -> Array:
        """Classical RK4 in ``substeps`` substeps of dt (the rows ``rows`` of the batch)."""
        p, h = self.p, self.dt / substeps
        a, c, g = (v if rows is None else v[rows] for v in (self.a, self.c, self.g))
        gamma = self.gamma if rows is None else self.gamma.take(rows)
        phi = self.phi if rows is None else self.phi.take(rows)

        def derivative(s: Array) -> Array:
            xi, w = s[:, p : 2 * p], s[:, 2 * p :]
            forced = drift("cubic", a, c, xi) + g * (u + gamma.times(w))
            return np.concatenate([xi + v_r, forced, phi.times(w)], axis=1)

        for _ in range(substeps):
            k1 = derivative(s)
            k2 = derivative(s + 0.5 * h * k1)
            k3 = derivative(s + 0.5 * h * k2)
            k4 = derivative(s + h * k3)
            s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return s


class TeamPlant:
    """Every agent's plant, batched by kind (module docstring)."""

    def __init__(self, plants: Sequence[AgentPlant]) -> None:
        groups: dict[tuple[object, ...], list[int]] = {}
        for i, plant in enumerate(plants):
            groups.setdefault(_kind(plant), []).append(i)
        self.n, self.p = len(plants), plants[0].p
        self.batches = [
            PlantBatch([plants[i] for i in members], np.array(members, dtype=np.intp))
            for members in groups.values()
        ]
        self._whole = len(self.batches) == 1  # rows in team order: no gather, no scatter
        self._w0 = [
            np.array(
                [
                    pl.disturbance.w0 if pl.disturbance else np.zeros(0)
                    for pl in (plants[i] for i in b.index)
                ]
            ).reshape(b.index.shape[0], b.r)
            for b in self.batches
        ]

    def initial(self, x0: Array, xi0: Array) -> TeamState:
        return TeamState(
            x=np.array(x0, dtype=float),
            xi=np.array(xi0, dtype=float),
            w=tuple(w.copy() for w in self._w0),
        )

    def step(self, state: TeamState, u: Array, v_r: Array) -> TeamState:
        """Every plant over one held-input sample, from u and v^r (N, p)."""
        p = self.p
        if self._whole:
            batch = self.batches[0]
            s = batch.step(state.x, state.xi, state.w[0], u, v_r)
            return TeamState(x=s[:, :p], xi=s[:, p : 2 * p], w=(s[:, 2 * p :],))
        x, xi, ws = np.empty_like(state.x), np.empty_like(state.xi), []
        for batch, w in zip(self.batches, state.w):
            i = batch.index
            s = batch.step(state.x[i], state.xi[i], w, u[i], v_r[i])
            x[i], xi[i] = s[:, :p], s[:, p : 2 * p]
            ws.append(s[:, 2 * p :])
        return TeamState(x=x, xi=xi, w=tuple(ws))

    def disturbances(self, state: TeamState) -> Array:
        """d_i = Gamma^d_i w^d_i of every agent (N, p), zero without a disturbance."""
        if self._whole:
            return self.batches[0].gamma.times(state.w[0])
        d = np.empty((self.n, self.p))
        for batch, w in zip(self.batches, state.w):
            d[batch.index] = batch.gamma.times(w)
        return d


def step_all(
    plants: list[AgentPlant], states: list[PlantState], us: list[Array], v_rs: list[Array]
) -> list[PlantState]:
    """Every agent's plant over one held-input sample, as a :class:`TeamPlant` steps them
    (the same bits as :meth:`AgentPlant.step` one at a time)."""
    team = TeamPlant(plants)
    groups = [
        np.array([states[i].w for i in b.index]).reshape(len(b.index), b.r) for b in team.batches
    ]
    now = TeamState(
        x=np.array([st.x for st in states]), xi=np.array([st.xi for st in states]), w=tuple(groups)
    )
    after = team.step(now, np.array(us), np.array(v_rs))
    out = list(states)
    for batch, w in zip(team.batches, after.w):
        for row, i in enumerate(batch.index):
            out[i] = PlantState(x=after.x[i].copy(), xi=after.xi[i].copy(), w=w[row].copy())
    return out
