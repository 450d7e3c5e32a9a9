"""The reference engine: the whole team's closed loop as stacked arrays, step by step.

The team's state is a few arrays: x and xi (N, p), each batch of controllers' packed states
(binform_agent.batch), each batch of plants' w^d (binform_sim.plant.dynamics). One step, in
the order of the lockstep protocol:

    z~_k  = (B^T (x) I_p) x_k - z*                   every edge at once (eq. a8)
    s_k   = what the sensing delivers (and the agents hold) of z~_k
    u^_k  = -(B (x) I_p) s_k                        a scatter over the edges, in edge order (eq. b1)
    u_k, v^r_k, d^_k, and the controllers' next states, one batch per kind of agent
    x, xi, w^d at t_k + dt                          one batch per kind of plant

Every product goes through binform_common.kernels, the functions the nodes call on their own
agent, so a distributed run of the same scenario reproduces this one bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from binform_agent.batch import ControllerBatch, kind
from binform_agent.controller import AgentConfig
from binform_agent.formation import edge_terms, formation_inputs
from binform_common.discretize import Array
from binform_common.exosystem import orbit
from binform_common.inputs import held_signs
from binform_common.kernels import Index
from binform_common.stamps import seconds, step_ns
from binform_sensor.models import Sensing, sensed
from binform_sensor.quantizer import edge_errors
from binform_sim.plant.dynamics import TeamPlant, TeamState
from binform_sim.scenario.model import Scenario
from binform_sim.trajectory import Trajectory

Rows = Index | slice


@dataclass
class Group:
    """A batch of controllers of one kind: its agents' rows ``rows`` of the team, and z_k."""

    rows: Rows
    batch: ControllerBatch
    z: Array


def _rows(members: list[int]) -> Rows:
    """A batch's rows of the team: a slice where they follow one another (no copy)."""
    first = members[0]
    if members == list(range(first, first + len(members))):
        return slice(first, first + len(members))
    return np.array(members, dtype=np.intp)


def controller_groups(configs: list[AgentConfig]) -> list[Group]:
    """The team's controllers batched by kind (binform_agent.batch.kind), in agent order."""
    kinds: dict[object, list[int]] = {}
    for i, cfg in enumerate(configs):
        kinds.setdefault(kind(cfg), []).append(i)
    groups = []
    for members in kinds.values():
        batch = ControllerBatch([configs[i] for i in members])
        groups.append(Group(_rows(members), batch, batch.initial()))
    return groups


class Engine:
    """Scenario ``s``'s team, advanced one step at a time (module docstring)."""

    def __init__(self, s: Scenario) -> None:
        self.s, n = s, s.n
        self.heads, self.tails = s.heads, s.tails  # 0-based index arrays
        m = s.m
        # the (agent, edge) pairs of B in edge order: edge k's head (+1), then its tail (-1)
        self.owner = np.stack([self.heads, self.tails], axis=1).reshape(2 * m)
        self.groups = controller_groups([s.agent_config(i) for i in range(1, n + 1)])
        self.plant = TeamPlant(s.plant_config().plants())
        self.state: TeamState = self.plant.initial(s.x0, s.xi0)
        self.sensing = Sensing(s.sensing) if s.sensing is not None else None
        self.held: Array | None = None

    def step(self, out: Trajectory, k: int, last: bool) -> None:
        """Record sample k into ``out`` and, unless ``last``, advance the team to k + 1."""
        s, n, p = self.s, self.s.n, self.s.p
        x, xi = self.state.x, self.state.xi
        z_error = edge_errors(x, self.heads, self.tails, s.z_star)
        received = sensed(self.sensing, z_error)  # what the coarse sensor sends
        if self.sensing is None:
            signs = received
            out.sent[k] = 1.0
        else:  # what the agents hold of it
            signs = self.held = held_signs(self.held, received)
            out.sent[k] = ~np.isnan(received[:, 0])
        u_hat = formation_inputs(self.owner, edge_terms(signs), n)
        u, v_r = np.empty((n, p)), np.empty((n, p))
        applied = []
        for g in self.groups:
            rows = g.rows
            ug, vg, dg = g.batch.command(g.z, u_hat[rows])
            u[rows], v_r[rows] = ug, vg
            if dg is not None:
                out.d_hat[k, rows] = dg
            applied.append(ug)
            self._estimates(out, k, g)
        out.x[k], out.xi[k], out.signs[k], out.z_error[k] = x, xi, signs, z_error
        out.u[k], out.v_r[k], out.u_hat[k] = u, v_r, u_hat
        out.d[k] = self.plant.disturbances(self.state)
        for batch, w in zip(self.plant.batches, self.state.w):
            if batch.r:
                out.w_d[k, batch.index, : batch.r] = w
        if last:
            return
        for g, ug in zip(self.groups, applied):
            rows = g.rows
            g.z = g.batch.advance(g.z, xi[rows], u_hat[rows], ug)  # y = h(xi) = xi
        self.state = self.plant.step(self.state, u, v_r)

    @staticmethod
    def _estimates(out: Trajectory, k: int, g: Group) -> None:
        """eta (followers), theta and xi^ of a batch at step k, by label."""
        b, z = g.batch, g.z
        q, p, r = b.q, b.p, b.r
        if b.follower:
            out.eta[k, g.rows, :q] = z[:, :q]
        if b.inputs == "y":
            out.theta[k, g.rows, :r] = z[:, q:]
        elif b.inputs == "f_y_u":
            out.xi_hat[k, g.rows] = z[:, q : q + p]
            out.theta[k, g.rows, : r - p] = z[:, q + p :]


def run_engine(s: Scenario, progress: Callable[[int, int], None] | None = None) -> Trajectory:
    """Simulate K = duration / dt steps; ``progress(k, K)`` is called now and then."""
    steps = s.steps
    engine = Engine(s)
    out = Trajectory.blank(s, steps + 1)
    out.t = seconds(np.arange(steps + 1, dtype=np.int64) * step_ns(s.dt))  # as stamped
    out.w_v = orbit(s.velocity.discretize(s.dt).ad, s.velocity.w0, steps + 1)  # v*(t_k)
    out.v_star = s.velocity.outputs(out.w_v)
    report_every = max(1, steps // 100)
    for k in range(steps + 1):
        engine.step(out, k, k == steps)
        if progress is not None and k % report_every == 0 and k < steps:
            progress(k, steps)
    if progress is not None:
        progress(steps, steps)
    return out
