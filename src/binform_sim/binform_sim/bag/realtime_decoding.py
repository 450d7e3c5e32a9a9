"""A realtime run's messages (topics at their own rates) into a :class:`Trajectory` on one
time base, and the realtime nodes' last diagnostics."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from binform_common import topics
from binform_common.discretize import Array
from binform_common.stamps import seconds
from binform_common.wire import OdometryCodec, array_layout, vector3_stamped
from binform_sensor.quantizer import edge_errors
from binform_sim.bag.decoding import recomputed, with_estimates
from binform_sim.bag.raw import BagError, Messages, doubles, stamps_ns
from binform_sim.bag.resample import grid_ns, zero_order_hold
from binform_sim.scenario import Scenario
from binform_sim.trajectory import Trajectory


def is_realtime(raw: dict[str, Messages]) -> bool:
    """A realtime run's bag: it holds the nodes' realtime diagnostics."""
    return any(t.startswith(topics.REALTIME_PREFIX) for t in raw)


def realtime_trajectory(
    raw: dict[str, Messages], bag: Path, s: Scenario
) -> tuple[Scenario, Trajectory]:
    """A realtime bag (topics at their own rates) resampled by zero-order hold onto the
    odometry's regular time base t_j = j / odom_rate_hz, up to the last /clock
    (:mod:`binform_sim.bag.resample`). The scenario returned has dt = that period."""
    rates = s.rates
    period = round(1e9 / rates.odom_rate_hz)
    clock = raw.get(topics.CLOCK, [])
    if len(clock) == 0:
        raise BagError(f"{bag}: a realtime bag without /clock")
    grid = grid_ns(period, int(stamps_ns(clock).max()))
    samples = grid.shape[0]
    duration = (samples - 1) * period * 1e-9
    sampled = replace(s, dt=period * 1e-9, duration=duration, realtime=rates)
    n, p, m = s.n, s.p, s.m
    vec_offset = vector3_stamped(topics.WORLD_FRAME).values_offset

    def held(topic: str, offset: int, count: int) -> Array:
        msgs = raw.get(topic, [])
        if len(msgs) == 0:
            raise BagError(f"{bag}: {topic} has no message")
        return zero_order_hold(stamps_ns(msgs), doubles(msgs, offset, count)[:, :p], grid)

    traj = recomputed(sampled, samples)
    traj.t = seconds(grid)
    traj.x = np.stack(
        [
            held(topics.odom(i), OdometryCodec(topics.WORLD_FRAME, f"agent_{i}").position_offset, 3)
            for i in range(1, n + 1)
        ],
        axis=1,
    )
    traj.xi = np.stack([held(topics.velocity_error(i), vec_offset, 3) for i in range(1, n + 1)], 1)
    traj.v_r = np.stack([held(topics.cmd_vel(i), vec_offset, 6) for i in range(1, n + 1)], 1)
    traj.u = np.stack([held(topics.force(i), vec_offset, 6) for i in range(1, n + 1)], 1)
    traj.signs = np.stack([held(topics.edge_sign(k), vec_offset, 3) for k in range(1, m + 1)], 1)
    traj.z_error = edge_errors(traj.x, s.heads, s.tails, s.z_star)
    for i in range(1, n + 1):
        msgs = raw.get(topics.controller_state(i))
        if msgs is None or len(msgs) == 0:
            continue
        labels, sizes, start = array_layout(bytes(msgs[0]))
        values = doubles(msgs, start, sum(sizes))
        stamps = np.round(values[:, -1] * 1e9).astype(np.int64)
        states = zero_order_hold(stamps, values, grid)
        column = 0
        for label, size in zip(labels, sizes):
            if label != "stamp":
                getattr(traj, label)[:, i - 1, :size] = states[:, column : column + size]
            column += size
    with_estimates(sampled, traj)
    return sampled, traj


def realtime_diagnostics(raw: dict[str, Messages]) -> dict[str, dict[str, float]]:
    """The last diagnostics message of each realtime node, by node name (labels from the
    message's own layout)."""
    out: dict[str, dict[str, float]] = {}
    for topic, msgs in raw.items():
        if not topic.startswith(topics.REALTIME_PREFIX) or len(msgs) == 0:
            continue
        last = bytes(msgs[-1])
        labels, sizes, start = array_layout(last)
        values = np.frombuffer(last, dtype="<f8", count=sum(sizes), offset=start)
        out[topic.removeprefix(topics.REALTIME_PREFIX)] = {
            label: float(v) for label, v in zip(labels, values)
        }
    return out
