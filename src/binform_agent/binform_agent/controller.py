"""One agent's complete digital controller: everything agent i computes, from what it may know.

Discrete-time semantics (shared by the centralized reference run and the distributed nodes):
at step k (t_k = k dt) the sensor has measured s_k = sign(z(t_k) - z*) on agent i's edges and
the agent has its own measurement y_k = h(xi(t_k)). From its controller state at k the agent
computes its commands (:meth:`AgentController.command`)

    u^_k  = -sum_k b_ik s_k                        (eq. b1)
    u_k   = u^_k - Gamma^d theta_k                 (eq. ud; no d^ in the plain variant)
    v^r_k = Gamma^v w_k (knows v*)  or  Gamma^v eta_k (follower, eq. imv),

the plant integrates with u_k and v^r_k held over [t_k, t_k + dt), and the agent advances its
own states with the exact zero-order-hold map of their linear dynamics
(:meth:`AgentController.advance`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from binform_agent.discretize import ZeroOrderHold
from binform_agent.disturbance_model import DisturbanceModel, ObserverModel
from binform_agent.formation import formation_input
from binform_agent.velocity_model import InternalModelVelocity, KnownVelocity, VelocitySource

Array = NDArray[np.float64]
Variant = Literal["plain", "internal_model", "observer"]
VARIANTS: tuple[Variant, ...] = ("plain", "internal_model", "observer")


@dataclass(frozen=True)
class AgentConfig:
    """What agent i knows: its id, its edges with b_ik, its velocity source and its models."""

    index: int
    dt: float
    edges: tuple[int, ...]
    incidence: tuple[float, ...]
    velocity: VelocitySource
    variant: Variant = "plain"
    disturbance: DisturbanceModel | None = None
    observer: ObserverModel | None = None

    @property
    def p(self) -> int:
        return int(self.velocity.gamma.shape[0])

    @property
    def is_follower(self) -> bool:
        return isinstance(self.velocity, InternalModelVelocity)


@dataclass(frozen=True)
class AgentState:
    """The controller states held by agent i (None where its variant has none)."""

    w: Array | None = None
    eta: Array | None = None
    theta: Array | None = None
    xi_hat: Array | None = None


@dataclass(frozen=True)
class Command:
    """What agent i sends at step k, plus the internal signals analysis wants to see."""

    u: Array
    v_r: Array
    u_hat: Array
    d_hat: Array | None


@dataclass
class AgentController:
    """Agent i's controller with its discretized maps precomputed once."""

    config: AgentConfig
    _velocity: ZeroOrderHold = field(init=False)
    _disturbance: ZeroOrderHold | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        cfg = self.config
        self._incidence = np.asarray(cfg.incidence, dtype=float)
        self._velocity = cfg.velocity.discretize(cfg.dt)
        if cfg.variant == "internal_model":
            assert cfg.disturbance is not None
            self._disturbance = cfg.disturbance.discretize(cfg.dt)
        elif cfg.variant == "observer":
            assert cfg.observer is not None
            self._disturbance = cfg.observer.discretize(cfg.dt)

    def initial_state(self) -> AgentState:
        cfg = self.config
        velocity = cfg.velocity
        w = velocity.w0.copy() if isinstance(velocity, KnownVelocity) else None
        eta = velocity.eta0.copy() if isinstance(velocity, InternalModelVelocity) else None
        theta = xi_hat = None
        if cfg.variant == "internal_model" and cfg.disturbance is not None:
            theta = cfg.disturbance.theta0.copy()
        if cfg.variant == "observer" and cfg.observer is not None:
            theta = cfg.observer.disturbance.theta0.copy()
            xi_hat = cfg.observer.xi_hat0.copy()
        return AgentState(w=w, eta=eta, theta=theta, xi_hat=xi_hat)

    def _disturbance_model(self) -> DisturbanceModel | None:
        cfg = self.config
        if cfg.variant == "observer" and cfg.observer is not None:
            return cfg.observer.disturbance
        return cfg.disturbance if cfg.variant == "internal_model" else None

    def command(self, state: AgentState, signs: Array) -> Command:
        """Commands at step k from the edge signs s_k (n_i, p) and the state at k."""
        u_hat = formation_input(self._incidence, signs)
        model = self._disturbance_model()
        d_hat = model.estimate(state.theta) if model is not None else None
        u = u_hat - d_hat if d_hat is not None else u_hat
        velocity = self.config.velocity
        source = state.w if isinstance(velocity, KnownVelocity) else state.eta
        return Command(u=u, v_r=velocity.gamma @ source, u_hat=u_hat, d_hat=d_hat)

    def advance(self, state: AgentState, y: Array, command: Command) -> AgentState:
        """Controller state at k+1 from the state, measurement y_k and commands at k."""
        w = eta = theta = xi_hat = None
        if state.w is not None:
            w = self._velocity.ad @ state.w
        if state.eta is not None:
            eta = self._velocity.step(state.eta, command.u_hat)
        cfg = self.config
        if cfg.variant == "internal_model" and self._disturbance is not None:
            theta = self._disturbance.step(state.theta, y)
        elif cfg.variant == "observer" and self._disturbance is not None:
            assert cfg.observer is not None and state.xi_hat is not None
            p = cfg.p
            inputs = np.concatenate([cfg.observer.plant.f(y), y, command.u])
            joint = self._disturbance.step(np.concatenate([state.xi_hat, state.theta]), inputs)
            xi_hat, theta = joint[:p], joint[p:]
        return AgentState(w=w, eta=eta, theta=theta, xi_hat=xi_hat)
