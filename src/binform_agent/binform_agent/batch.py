"""The controllers of a batch of agents of one kind, advanced as rows (binform_agent.controller
for the discrete-time semantics): one agent's node runs a batch of one, the reference run one
batch per kind of agent, with the same kernels (binform_common.kernels), so both compute the
same bits.

Each agent's controller states are packed in one row z = (velocity state, rejection states):
w (a copy of the exosystem) or eta (eq. imv), then theta (eq. im.d) or (xi^, theta) (Sec. 5).
Two products per step:

    (v^r_k, d^_k) = O z_k                                       (eqs. imv, control.d)
    z_{k+1}       = S (z_k, u^_k, inputs of the rejection)      (exact zero-order holds)

with O and S block diagonal in the velocity source and the rejection strategy; u_k = u^_k - d^_k.
Agents are batched by :func:`kind`: the same source, strategy, sizes, plant family and zero
columns of O and S (so a batch of one skips the columns its batch skips).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from binform_agent.rejection import ObserverRejection, Rejection, Variant
from binform_agent.velocity import VelocitySource
from binform_common.discretize import Array
from binform_common.exosystem import InternalModel
from binform_common.kernels import Product, pattern
from binform_common.plant_model import PlantModel, drift


class AgentConfig(Protocol):
    """What a batch reads of binform_agent.controller.AgentConfig."""

    @property
    def p(self) -> int: ...
    @property
    def is_follower(self) -> bool: ...
    @property
    def variant(self) -> Variant: ...

    @property
    def dt(self) -> float: ...
    @property
    def velocity(self) -> VelocitySource: ...
    @property
    def rejection(self) -> Rejection: ...


Kind = tuple[object, ...]


def _block(*rows: tuple[Array, ...]) -> Array:
    return np.block([list(r) for r in rows]) if rows else np.zeros((0, 0))


def _matrices(cfg: AgentConfig) -> tuple[Array, Array]:
    """(O, S) of one agent (module docstring)."""
    p, source, rejection = cfg.p, cfg.velocity, cfg.rejection
    q, r = source.size, rejection.packed(p)
    zoh = source.discretize(cfg.dt)
    follower = isinstance(source, InternalModel)
    estimator = rejection.estimator(p)
    out = source.gamma
    if estimator is not None:
        out = _block((source.gamma, np.zeros((p, r))), (np.zeros((p, q)), estimator))
    held = rejection.discretize(cfg.dt, p)
    m = held.bd.shape[1] if r else 0
    v_in = zoh.bd if follower else np.zeros((q, 0))
    state = np.zeros((q + r, q + r + v_in.shape[1] + m))
    state[:q, :q] = zoh.ad
    state[:q, q + r : q + r + v_in.shape[1]] = v_in
    if r:
        state[q:, q : q + r] = held.ad
        state[q:, q + r + v_in.shape[1] :] = held.bd
    return out, state


def _plant(cfg: AgentConfig) -> PlantModel | None:
    return cfg.rejection.plant if isinstance(cfg.rejection, ObserverRejection) else None


def kind(cfg: AgentConfig) -> Kind:
    """What agents batched together share."""
    out, state = _matrices(cfg)
    plant = _plant(cfg)
    family = plant.family if plant is not None else None
    return (cfg.p, cfg.is_follower, cfg.variant, family, out.shape, state.shape) + tuple(
        pattern(m) for m in (out, state)
    )


@dataclass
class ControllerBatch:
    """The controllers of agents of one :func:`kind`, rows in the order given."""

    configs: Sequence[AgentConfig]

    def __post_init__(self) -> None:
        first = self.configs[0]
        self.p = p = first.p
        self.follower = first.is_follower
        self.inputs = first.rejection.inputs
        self.rejects = first.rejection.estimator(p) is not None
        self.q = first.velocity.size
        self.r = first.rejection.packed(p)
        pairs = [_matrices(c) for c in self.configs]
        self._out = Product.of([o for o, _ in pairs])
        self._state = Product.of([s for _, s in pairs])
        plants = [_plant(c) for c in self.configs]
        self._family = plants[0].family if plants[0] is not None else "linear"
        self._a = np.array([[pl.a if pl else 0.0] for pl in plants])
        self._c = np.array([[pl.c if pl else 0.0] for pl in plants])

    def initial(self) -> Array:
        """z_0 of every agent (B, q + r)."""
        rows = []
        for cfg in self.configs:
            source, rejection = cfg.velocity, cfg.rejection
            start = source.s0 if isinstance(source, InternalModel) else source.w0
            parts = [start, *rejection.initial_state().values()]
            if isinstance(rejection, ObserverRejection):  # packed as (xi^, theta)
                parts = [start, rejection.xi_hat0, rejection.model.s0]
            rows.append(np.concatenate(parts))
        return np.array(rows, dtype=float).reshape(len(rows), self.q + self.r)

    def command(self, z: Array, u_hat: Array) -> tuple[Array, Array, Array | None]:
        """(u, v^r, d^) of every row at step k from z_k and u^_k (B, p)."""
        o = self._out.times(z)
        p = self.p
        if not self.rejects:
            return u_hat, o[:, :p], None
        d_hat = o[:, p:]
        return u_hat - d_hat, o[:, :p], d_hat

    def advance(self, z: Array, y: Array, u_hat: Array, u: Array) -> Array:
        """z_{k+1} from z_k, the measurement y_k, u^_k and the applied u_k."""
        parts = [z]
        if self.follower:
            parts.append(u_hat)
        if self.inputs == "y":
            parts.append(y)
        elif self.inputs == "f_y_u":
            parts += [drift(self._family, self._a, self._c, y), y, u]
        return self._state.times(np.concatenate(parts, axis=1))

    # -- one agent, on Python floats (its node): the same terms in the same order ----------
    def command_one(
        self, z: list[float], u_hat: list[float]
    ) -> tuple[list[float], list[float], list[float] | None]:
        """:meth:`command` of a batch of one, on lists."""
        o = self._out.times_one(z)
        p = self.p
        if not self.rejects:
            return u_hat, o[:p], None
        d_hat = o[p:]
        return [a - d for a, d in zip(u_hat, d_hat)], o[:p], d_hat

    def advance_one(
        self, z: list[float], y: list[float], u_hat: list[float], u: list[float]
    ) -> list[float]:
        """:meth:`advance` of a batch of one, on lists."""
        inputs = list(z)
        if self.follower:
            inputs += u_hat
        if self.inputs == "y":
            inputs += y
        elif self.inputs == "f_y_u":
            a, c = float(self._a[0, 0]), float(self._c[0, 0])
            if self._family == "cubic":
                inputs += [-a * v - c * (v * v * v) for v in y]
            else:
                inputs += [-a * v for v in y]
            inputs += y + u
        return self._state.times_one(inputs)
