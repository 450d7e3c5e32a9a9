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
from binform_common.inputs import held_signs
from binform_common.stamps import seconds, step_ns
from binform_sensor.models import Sensing, sensed
from binform_sim.plant.dynamics import step_all
from binform_sim.run.summary import RunInfo
from binform_sim.scenario.model import Scenario
from binform_sim.trajectory import Trajectory


def run_reference(s: Scenario, progress: Callable[[int, int], None] | None = None) -> Trajectory:
    """Simulate K = duration / dt steps; ``progress(k, K)`` is called now and then."""
    steps, n = s.steps, s.n
    heads = [h - 1 for h, _ in s.edges]
    tails = [t - 1 for _, t in s.edges]
    controllers = [AgentController(s.agent_config(i)) for i in range(1, n + 1)]
    plants = s.plant_config().plants()
    agent_states = [c.initial_state() for c in controllers]
    plant_states = [pl.initial_state(s.x0[i], s.xi0[i]) for i, pl in enumerate(plants)]
    edge_index = [[k - 1 for k in c.config.edges] for c in controllers]
    followers = [c.config.is_follower for c in controllers]
    out = Trajectory.blank(s, steps + 1)
    out.t = seconds(np.arange(steps + 1, dtype=np.int64) * step_ns(s.dt))  # as stamped
    exo = s.velocity
    w_v = exo.w0.copy()
    w_v_step = exo.discretize(s.dt).ad  # ground truth v*(t_k), for analysis only
    report_every = max(1, steps // 100)
    sensing = Sensing(s.sensing) if s.sensing is not None else None
    held = None  # what the agents hold of every edge (sensing models only)
    for k in range(steps + 1):
        x = np.array([ps.x for ps in plant_states])
        received = sensed(sensing, x, heads, tails, s.z_star)  # what the coarse sensor sends
        if sensing is None:
            signs = received
            out.sent[k] = 1.0
        else:  # what the agents hold of it
            signs = held = held_signs(held, received)
            out.sent[k] = ~np.isnan(received[:, 0])
        out.x[k], out.signs[k] = x, signs
        out.z_error[k] = x[heads] - x[tails] - s.z_star
        out.w_v[k], out.v_star[k] = w_v, exo.output(w_v)
        commands = []
        for i, (ctrl, state, ps) in enumerate(zip(controllers, agent_states, plant_states)):
            cmd = ctrl.command(state, signs[edge_index[i]])
            commands.append(cmd)
            out.xi[k, i], out.u[k, i], out.u_hat[k, i], out.v_r[k, i] = (
                ps.xi,
                cmd.u,
                cmd.u_hat,
                cmd.v_r,
            )
            out.d[k, i] = plants[i].disturbance_value(ps)
            if cmd.d_hat is not None:
                out.d_hat[k, i] = cmd.d_hat
            for label, value in state.labelled(followers[i]).items():  # eta, theta, xi_hat
                getattr(out, label)[k, i, : value.shape[0]] = value
            if ps.w.shape[0]:
                out.w_d[k, i, : ps.w.shape[0]] = ps.w
        if k == steps:
            break
        for i, ctrl in enumerate(controllers):
            y = plants[i].model.h(plant_states[i].xi)
            agent_states[i] = ctrl.advance(agent_states[i], y, commands[i])
        plant_states = step_all(
            plants, plant_states, [c.u for c in commands], [c.v_r for c in commands]
        )
        w_v = w_v_step @ w_v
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
