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

from binform_agent.batch import ControllerBatch
from binform_agent.rejection import (
    NoRejection,
    ObserverRejection,
    Rejection,
    RejectionState,
    Variant,
)
from binform_agent.velocity import VelocitySource, is_follower
from binform_common.discretize import Array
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
    """The controller states held by agent i (views of its packed row, see
    binform_agent.batch, when the controller made them)."""

    velocity: Array  # w (an exosystem copy) or eta (a follower's internal model)
    rejection: RejectionState  # theta (and xi^) of the disturbance rejection
    packed: Array | None = field(default=None, compare=False)
    listed: list[float] | None = field(default=None, compare=False)  # packed, as floats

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
    listed: tuple[list[float], list[float]] | None = field(default=None, compare=False)  # u^, u


@dataclass
class AgentController:
    """Agent i's controller: a batch of one of binform_agent.batch, the reference run's
    kernels on this agent alone."""

    config: AgentConfig

    def __post_init__(self) -> None:
        cfg = self.config
        self._incidence = [float(b) for b in cfg.incidence]
        self._batch = ControllerBatch([cfg])
        self._q = cfg.velocity.size
        self._observer = isinstance(cfg.rejection, ObserverRejection)

    def _state(self, packed: Array, listed: list[float] | None = None) -> AgentState:
        q = self._q
        return AgentState(
            velocity=packed[:q],
            rejection=self.config.rejection.unpack(packed[q:]),
            packed=packed,
            listed=listed,
        )

    def _listed(self, state: AgentState) -> list[float]:
        if state.listed is not None:
            return state.listed
        return self._packed(state).tolist()  # type: ignore[no-any-return]

    def _packed(self, state: AgentState) -> Array:
        if state.packed is not None:
            return state.packed
        rejection = state.rejection
        if self._observer:
            rejection = {"xi_hat": rejection["xi_hat"], "theta": rejection["theta"]}
        return np.concatenate([state.velocity, *rejection.values()])

    def initial_state(self) -> AgentState:
        return self._state(self._batch.initial()[0])

    def command(self, state: AgentState, signs: Array) -> Command:
        """Commands at step k from the edge signs s_k (n_i, p) and the state at k (on Python
        floats: the batch of one of binform_agent.batch, the terms of formation_input)."""
        u_hat = []
        rows = signs.tolist()
        for axis in range(self.config.p):
            acc = 0.0
            for b, row in zip(self._incidence, rows):
                acc = acc + b * row[axis]
            u_hat.append(-acc)
        u, v_r, d_hat = self._batch.command_one(self._listed(state), u_hat)
        return Command(
            u=np.array(u),
            v_r=np.array(v_r),
            u_hat=np.array(u_hat),
            d_hat=None if d_hat is None else np.array(d_hat),
            listed=(u_hat, u),
        )

    def advance(self, state: AgentState, y: Array, command: Command) -> AgentState:
        """Controller state at k+1 from the state, measurement y_k and commands at k."""
        u_hat, u = command.listed or (command.u_hat.tolist(), command.u.tolist())
        packed = self._batch.advance_one(self._listed(state), y.tolist(), u_hat, u)
        return self._state(np.array(packed), packed)
