"""The centralized reference run: the whole closed loop in one process, step by step.

It calls exactly the per-agent functions the distributed nodes call (sensor law, agent
controller, plant integrator; with a ``sensing:`` section the same edge models and the same
holding of the last value) in the order of the lockstep protocol, so a distributed run of
the same scenario must reproduce it to rounding (see binform_agent.controller for the
discrete-time semantics).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from binform_agent.controller import AgentController
from binform_common.discretize import dot
from binform_common.inputs import held_signs
from binform_common.stamps import seconds, step_ns
from binform_sensor.models import Sensing, sensed
from binform_sensor.quantizer import edge_errors
from binform_sim.plant.dynamics import step_all
from binform_sim.run.summary import RunInfo
from binform_sim.scenario.model import Scenario
from binform_sim.trajectory import Trajectory


def run_reference(s: Scenario, progress: Callable[[int, int], None] | None = None) -> Trajectory:
    """Simulate K = duration / dt steps; ``progress(k, K)`` is called now and then."""
    steps, n = s.steps, s.n
    heads, tails = s.heads, s.tails
    controllers = [AgentController(s.agent_config(i)) for i in range(1, n + 1)]
    plants = s.plant_config().plants()
    agent_states = [c.initial_state() for c in controllers]
    plant_states = [pl.initial_state(s.x0[i], s.xi0[i]) for i, pl in enumerate(plants)]
    edge_index = [[k - 1 for k in c.config.edges] for c in controllers]
    followers = [c.config.is_follower for c in controllers]
    out = Trajectory.blank(s, steps + 1)
    out.t = seconds(np.arange(steps + 1, dtype=np.int64) * step_ns(s.dt))  # as stamped
    # each agent's rows of its estimates (eta, theta, xi_hat: AgentConfig.state_layout), its
    # disturbance state w^d and its d^ (a strategy that estimates d), filled in step by step
    estimates = [
        {label: getattr(out, label)[:, i, :size] for label, size in c.config.state_layout()}
        for i, c in enumerate(controllers)
    ]
    w_d = [out.w_d[:, i, : ps.w.shape[0]] for i, ps in enumerate(plant_states)]
    d_hat = [out.d_hat[:, i] for i in range(n)]
    exo = s.velocity
    w_v = exo.w0.copy()
    w_v_step = exo.discretize(s.dt).ad  # ground truth v*(t_k), for analysis only
    report_every = max(1, steps // 100)
    sensing = Sensing(s.sensing) if s.sensing is not None else None
    held = None  # what the agents hold of every edge (sensing models only)
    for k in range(steps + 1):
        x = np.array([ps.x for ps in plant_states])
        z_error = edge_errors(x, heads, tails, s.z_star)
        received = sensed(sensing, z_error)  # what the coarse sensor sends
        if sensing is None:
            signs = received
            out.sent[k] = 1.0
        else:  # what the agents hold of it
            signs = held = held_signs(held, received)
            out.sent[k] = ~np.isnan(received[:, 0])
        commands = [
            ctrl.command(state, signs[edges])
            for ctrl, state, edges in zip(controllers, agent_states, edge_index)
        ]
        out.x[k], out.signs[k] = x, signs
        out.z_error[k] = z_error
        out.w_v[k], out.v_star[k] = w_v, exo.output(w_v)
        out.xi[k] = [ps.xi for ps in plant_states]
        us, v_rs = [c.u for c in commands], [c.v_r for c in commands]
        out.u[k], out.v_r[k] = us, v_rs
        out.u_hat[k] = [c.u_hat for c in commands]
        out.d[k] = [pl.disturbance_value(ps) for pl, ps in zip(plants, plant_states)]
        for i, (state, cmd, ps) in enumerate(zip(agent_states, commands, plant_states)):
            if cmd.d_hat is not None:
                d_hat[i][k] = cmd.d_hat
            for label, value in state.labelled(followers[i]).items():
                estimates[i][label][k] = value
            if ps.w.shape[0]:
                w_d[i][k] = ps.w
        if k == steps:
            break
        for i, ctrl in enumerate(controllers):
            y = plants[i].model.h(plant_states[i].xi)
            agent_states[i] = ctrl.advance(agent_states[i], y, commands[i])
        plant_states = step_all(plants, plant_states, us, v_rs)
        w_v = dot(w_v_step, w_v)
        if progress is not None and k % report_every == 0:
            progress(k, steps)
    if progress is not None:
        progress(steps, steps)
    return out


def run_info(s: Scenario, wall: float) -> RunInfo:
    """metrics.json's ``run`` of a reference run of ``s`` that took ``wall`` s."""
    return RunInfo(
        kind="reference",
        scenario=s.name,
        dt=s.dt,
        duration=s.duration,
        steps=s.steps,
        wall_time_s=wall,
        steps_per_s=s.steps / wall if wall else None,
    )
