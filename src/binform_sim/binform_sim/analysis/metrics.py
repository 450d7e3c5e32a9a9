"""Metrics of a run: how close it came to what the paper proves.

Norms are Euclidean per agent or per edge; "peak" is the maximum over the run, "tail" the
last ``tail_fraction`` of the samples. The formation error is e(t) = max_k |z~_k(t)|
(``formation_error``: the sensor's own, ``binform_sensor.quantizer``, which the live view
shows too).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from binform_sensor.quantizer import formation_error as formation_error  # e(t), re-exported
from binform_sim.trajectory import Trajectory

Array = NDArray[np.float64]
TAIL_FRACTION = 0.1  # the tail is the last 10 % of the samples


def tail_start(samples: int, tail_fraction: float = TAIL_FRACTION) -> int:
    """Index of the first sample of the tail (at least the last sample)."""
    return samples - max(1, int(np.ceil(tail_fraction * samples)))


def norms(a: Array) -> Array:
    """|.| over the last axis, NaN where the entry does not exist."""
    return np.asarray(np.sqrt(np.sum(a**2, axis=-1)), dtype=float)


def _worst(a: Array) -> Array:
    """max over agents/edges of per-entity norms, ignoring entities without the signal."""
    if a.shape[-1] == 0:  # nobody has the signal (e.g. theta without a disturbance)
        return np.full(a.shape[0], np.nan)
    per_entity = norms(a)
    present = ~np.all(np.isnan(per_entity), axis=0)
    if not present.any():
        return np.full(a.shape[0], np.nan)
    return np.asarray(np.max(per_entity[:, present], axis=1), dtype=float)


def rms_over_time(a: Array) -> Array:
    """sqrt(mean over samples of a^2) per entity of ``a`` (samples, E), summed in one order
    whatever ``a``'s memory layout: numpy sums a contiguous axis pairwise and a strided one
    row by row, so the same values from a bag and from a reference run gave different last
    digits."""
    per_entity = np.ascontiguousarray(np.square(a).T)  # (E, samples): samples contiguous
    return np.asarray(np.sqrt(np.mean(per_entity, axis=1)), dtype=float)


def time_to_tolerance(
    t: Array, error: Array, tolerance: float
) -> tuple[float | None, float | None]:
    """(first time e <= tol, time from which e stays <= tol), None where never."""
    below = error <= tolerance
    if not below.any():
        return None, None
    first = float(t[np.argmax(below)])
    above = np.flatnonzero(~below)
    if above.size == 0:
        return first, float(t[0])
    settle = above[-1] + 1
    return first, float(t[settle]) if settle < t.size else None


def messages_per_second(traj: Trajectory) -> Array:
    """Communication cost: real samples delivered per second on each edge, (M,).

    Counts the steps whose /edge_k/sign carried a sample (``traj.sent``; a hold marker is not
    one) over the run's samples x dt, so the ideal sensor's rate is exactly 1/dt. The same
    for a bag (:func:`binform_sim.bag.reader.read_trajectory`) and a reference run."""
    samples = traj.t.size
    if samples < 2:
        return np.full(traj.sent.shape[1], np.nan)
    dt = float(traj.t[-1] - traj.t[0]) / (samples - 1)
    return np.asarray(np.nansum(traj.sent, axis=0) / (samples * dt), dtype=float)


def _summary(signal: Array, tail: slice) -> dict[str, float] | None:
    if np.all(np.isnan(signal)):
        return None
    return {
        "peak": float(np.nanmax(signal)),
        "tail_max": float(np.nanmax(signal[tail])),
        "final": float(signal[-1]),
    }


def compute_metrics(
    traj: Trajectory, tolerance: float = 0.05, tail_fraction: float = TAIL_FRACTION
) -> dict[str, Any]:
    """All metrics of one run as a JSON-ready dict."""
    samples = traj.t.size
    tail = slice(tail_start(samples, tail_fraction), samples)
    duration = float(traj.t[-1] - traj.t[0])
    error = formation_error(traj.z_error)
    edge_norms = norms(traj.z_error)
    first, settle = time_to_tolerance(traj.t, error, tolerance)
    flips = np.any(np.diff(traj.signs, axis=0) != 0, axis=2)
    switches = flips.sum(axis=0)
    tail_seconds = float(traj.t[-1] - traj.t[tail.start])
    tail_switches = flips[tail.start :].sum(axis=0)
    velocity_error = _worst(traj.xi + traj.v_r - traj.v_star[:, None, :])
    return {
        "tolerance": tolerance,
        "tail_fraction": tail_fraction,
        "tail_start": float(traj.t[tail.start]),
        "formation_error": {
            "initial": float(error[0]),
            "tail_max": float(error[tail].max()),
            "tail_rms": float(np.sqrt(np.mean(error[tail] ** 2))),
            "per_edge_tail_max": [float(v) for v in edge_norms[tail].max(axis=0)],
            "per_edge_tail_rms": [float(v) for v in rms_over_time(edge_norms[tail])],
            "time_to_tolerance": first,
            "settling_time": settle,
        },
        "velocity_tracking_error": _summary(velocity_error, tail),
        "reference_velocity_error": _summary(_worst(traj.v_r - traj.v_star[:, None, :]), tail),
        "xi": _summary(_worst(traj.xi), tail),
        "eta_error": _summary(_worst(traj.eta - traj.w_v[:, None, :]), tail),
        "theta_error": _summary(_worst(traj.theta - traj.w_d), tail),
        "disturbance_error": _summary(_worst(traj.d_hat - traj.d), tail),
        "xi_error": _summary(_worst(traj.xi - traj.xi_hat), tail),
        "communication": {
            "samples_per_edge": [int(v) for v in np.nansum(traj.sent, axis=0)],
            "messages_per_second_per_edge": [float(v) for v in messages_per_second(traj)],
        },
        "sign_switches": {
            "per_edge": [int(v) for v in switches],
            "per_edge_per_second": [float(v / duration) if duration else 0.0 for v in switches],
            "tail_per_edge_per_second": [
                float(v / tail_seconds) if tail_seconds else 0.0 for v in tail_switches
            ],
        },
    }
