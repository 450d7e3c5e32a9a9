"""A lockstep run's messages into a :class:`Trajectory`, and what every decoding shares.

Each topic's messages have one fixed layout, so a topic is decoded at once with numpy from
its (messages x size) bytes. Signals the bag does not carry are recomputed from the
scenario: w^v and v* stepped as the reference run steps them (the same bits,
:func:`binform_common.exosystem.orbit`), the disturbance exosystems' states by doubling (to
rounding, :func:`binform_common.exosystem.orbit_by_doubling`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from binform_agent.rejection import InternalModelRejection, ObserverRejection
from binform_common import topics
from binform_common.discretize import Array, expm
from binform_common.exosystem import orbit, orbit_by_doubling
from binform_common.stamps import seconds
from binform_common.wire import OdometryCodec, array_layout, vector3_stamped
from binform_sensor.quantizer import edge_errors
from binform_sim.bag.raw import BagError, Messages, doubles, stamps_ns
from binform_sim.scenario import Scenario
from binform_sim.trajectory import Trajectory, held_over


def lockstep_trajectory(
    raw: dict[str, Messages], bag: Path, s: Scenario
) -> tuple[Scenario, Trajectory]:
    """A lockstep bag: every step topic holds one message per step k = 0..K, decoded at once
    per topic; the samples are the steps every topic holds (``bag`` names the source in
    errors)."""
    samples = min(len(v) for t, v in raw.items() if t != topics.SCENARIO)
    n, p, m = s.n, s.p, s.m
    vec_offset = vector3_stamped(topics.WORLD_FRAME).values_offset

    def per(topic_of: Callable[[int], str], count: int, codec_offset: int, entities: int) -> Array:
        out = np.empty((samples, entities, p))
        for e in range(entities):
            msgs = raw.get(topic_of(e + 1), [])[:samples]
            if len(msgs) < samples:
                raise BagError(f"{bag}: {topic_of(e + 1)} has {len(msgs)} of {samples} steps")
            out[:, e] = doubles(msgs, codec_offset, count)[:, :p]
        return out

    x = np.empty((samples, n, p))
    for i in range(1, n + 1):
        offset = OdometryCodec(topics.WORLD_FRAME, f"agent_{i}").position_offset
        x[:, i - 1] = doubles(raw[topics.odom(i)][:samples], offset, 3)[:, :p]
    xi = per(topics.velocity_error, 3, vec_offset, n)
    v_r = per(topics.cmd_vel, 6, vec_offset, n)  # same header as Vector3Stamped, 6 doubles
    u = per(topics.force, 6, vec_offset, n)
    signs = per(topics.edge_sign, 3, vec_offset, m)
    sent, signs = held_over(signs)
    t = seconds(stamps_ns(raw[topics.CLOCK][:samples]))
    traj = recomputed(s, samples)
    traj.t, traj.x, traj.xi, traj.u, traj.v_r, traj.signs = t, x, xi, u, v_r, signs
    traj.sent = sent
    traj.z_error = np.ascontiguousarray(edge_errors(x, s.heads, s.tails, s.z_star))
    for i in range(1, n + 1):
        msgs = raw.get(topics.controller_state(i))
        if msgs is None or len(msgs) == 0:
            continue
        fill_states(traj, i, msgs[:samples])
    with_estimates(s, traj)
    return s, traj


def fill_states(traj: Trajectory, agent: int, msgs: Messages) -> None:
    """Unpack /agent_i/controller_state by the labels its layout carries (eta, theta,
    xi_hat, then the stamp)."""
    labels, sizes, start = array_layout(bytes(msgs[0]))
    total = sum(sizes)
    values = doubles(msgs, start, total)
    column = 0
    for label, size in zip(labels, sizes):
        if label != "stamp":
            getattr(traj, label)[: values.shape[0], agent - 1, :size] = values[
                :, column : column + size
            ]
        column += size


def recomputed(s: Scenario, samples: int) -> Trajectory:
    """A blank Trajectory with v*, w^v and the disturbances, which bags do not carry,
    recomputed from the scenario; the rest is overwritten from the bag."""
    traj = Trajectory.blank(s, samples)
    traj.w_v = orbit(s.velocity.discretize(s.dt).ad, s.velocity.w0, samples)
    traj.v_star = s.velocity.outputs(traj.w_v)  # as the reference run steps them
    traj.d = np.zeros((samples, s.n, s.p))
    for i, dist in enumerate(s.disturbances):
        if dist is None:
            continue
        exo = dist.exosystem
        w_d = orbit_by_doubling(expm(exo.phi * s.dt), exo.w0, samples)  # to rounding
        traj.w_d[:, i, : exo.size] = w_d
        traj.d[:, i] = traj.w_d[:, i, : exo.size] @ exo.gamma.T
    return traj


def with_estimates(s: Scenario, traj: Trajectory) -> None:
    """d^_i = Gamma^d_i theta_i of every agent whose strategy estimates d (every sample at
    once; NaN elsewhere), and u^ = u + d^ where there is one."""
    samples, n, p = traj.u.shape
    traj.d_hat = np.full((samples, n, p), np.nan)
    for i in range(1, n + 1):
        rejection = s.agent_config(i).rejection
        if isinstance(rejection, (InternalModelRejection, ObserverRejection)):
            model = rejection.model
            traj.d_hat[:, i - 1] = traj.theta[:, i - 1, : model.size] @ model.gamma.T
    traj.u_hat = np.where(np.isnan(traj.d_hat), traj.u, traj.u + np.nan_to_num(traj.d_hat))
