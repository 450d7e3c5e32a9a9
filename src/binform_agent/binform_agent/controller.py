"""One agent's complete digital controller: everything agent i computes, from what it may know.

Discrete-time semantics (shared by the centralized reference run and the distributed nodes):
at step k (t_k = k dt) the sensor has measured s_k = sign(z(t_k) - z*) on agent i's edges and
the agent has its own measurement y_k = h(xi(t_k)). From its controller state at k the agent
computes its commands (:meth:`AgentController.command`)

    u^_k  = -sum_k b_ik s_k                        (eq. b1)
    u_k   = u^_k - d^_k                            (eq. ud; d^ per binform_agent.rejection)
    v^r_k = Gamma^v w_k (knows v*)  or  Gamma^v eta_k (follower, eq. imv),

the plant integrates with u_k and v^r_k held over [t_k, t_k + dt), and the agent advances its
own states with the exact zero-order-hold map of their linear dynamics
(:meth:`AgentController.advance`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from binform_agent.formation import formation_input
from binform_agent.rejection import NoRejection, Rejection, RejectionState, Variant
from binform_agent.velocity import VelocitySource, is_follower
from binform_common.discretize import Array, ZeroOrderHold, dot
from binform_common.exosystem import InternalModel
from binform_common.inputs import SignAlphabet

StateLayout = tuple[tuple[str, int], ...]
"""(label, size) of each published controller state, in message order."""


@dataclass(frozen=True)
class AgentConfig:
    """What agent i knows: its id, its edges with b_ik, its velocity source and its
    disturbance-rejection strategy (with its own plant model where the strategy needs it),
    and what its edges' sensing models may send (``signs``, one per edge; empty: the ideal
    sign on every edge)."""

    index: int
    dt: float
    edges: tuple[int, ...]
    incidence: tuple[float, ...]
    velocity: VelocitySource
    rejection: Rejection = field(default_factory=NoRejection)
    signs: tuple[SignAlphabet, ...] = ()

    def sign_alphabet(self, edge: int) -> SignAlphabet:
        """What own edge number ``edge`` (position in ``edges``) may send."""
        return self.signs[edge] if self.signs else SignAlphabet()

    @property
    def p(self) -> int:
        return int(self.velocity.gamma.shape[0])

    @property
    def variant(self) -> Variant:
        return self.rejection.variant

    @property
    def is_follower(self) -> bool:
        return is_follower(self.velocity)

    def state_layout(self) -> StateLayout:
        """Labels and sizes of the estimates on /agent_i/controller_state: the follower's eta,
        then the rejection strategy's states (a leader's exosystem copy is not an estimate)."""
        own = (("eta", self.velocity.size),) if self.is_follower else ()
        return own + self.rejection.layout()


@dataclass(frozen=True)
class AgentState:
    """The controller states held by agent i."""

    velocity: Array  # w (an exosystem copy) or eta (a follower's internal model)
    rejection: RejectionState  # theta (and xi^) of the disturbance rejection

    def labelled(self, follower: bool) -> dict[str, Array]:
        """The estimates by label, as :meth:`AgentConfig.state_layout` lists them."""
        return {**({"eta": self.velocity} if follower else {}), **self.rejection}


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

    def __post_init__(self) -> None:
        cfg = self.config
        self._incidence = np.asarray(cfg.incidence, dtype=float)
        self._velocity = cfg.velocity.discretize(cfg.dt)
        self._follower = cfg.is_follower
        self._rejection_step = cfg.rejection.discretize(cfg.dt)
        self._gamma_v = cfg.velocity.gamma

    def initial_state(self) -> AgentState:
        v = self.config.velocity
        start = v.s0 if isinstance(v, InternalModel) else v.w0
        return AgentState(velocity=start.copy(), rejection=self.config.rejection.initial_state())

    def command(self, state: AgentState, signs: Array) -> Command:
        """Commands at step k from the edge signs s_k (n_i, p) and the state at k."""
        u_hat = formation_input(self._incidence, signs)
        d_hat = self.config.rejection.estimate(state.rejection)
        u = u_hat - d_hat if d_hat is not None else u_hat
        return Command(u=u, v_r=dot(self._gamma_v, state.velocity), u_hat=u_hat, d_hat=d_hat)

    def advance(self, state: AgentState, y: Array, command: Command) -> AgentState:
        """Controller state at k+1 from the state, measurement y_k and commands at k."""
        if self._follower:
            velocity = self._velocity.step(state.velocity, command.u_hat)
        else:
            velocity = dot(self._velocity.ad, state.velocity)
        return AgentState(
            velocity=velocity, rejection=self._rejection_step(state.rejection, y, command.u)
        )
