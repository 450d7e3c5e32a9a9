"""Signals sampled at their own rates, put onto one time base by zero-order hold (ROS-free).

A realtime bag holds each topic at the rate its node publishes it (odometry at the odometry
rate, signs at the sensor rate, commands at the control rate, /clock at the plant rate). The
analysis wants one sample per time step, so every signal is resampled onto a regular grid
t_j = j T (T: the odometry period) by zero-order hold, the value a node would have held at
t_j: the last sample stamped at or before t_j (NaN before the first), exactly what the
plant applies to a command between two updates (docs/concepts/binary-law.md,
"Discrete-time semantics").
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def grid_ns(period_ns: int, end_ns: int) -> NDArray[np.int64]:
    """The regular time base 0, T, 2T, ... up to and including ``end_ns``."""
    if period_ns <= 0:
        raise ValueError(f"the resampling period must be positive, got {period_ns} ns")
    return np.arange(0, end_ns // period_ns + 1, dtype=np.int64) * period_ns


def hold_indices(stamps_ns: NDArray[np.int64], grid: NDArray[np.int64]) -> NDArray[np.int64]:
    """For each grid time, the index of the last sample stamped at or before it (-1: none).
    ``stamps_ns`` must be non-decreasing."""
    return np.searchsorted(stamps_ns, grid, side="right").astype(np.int64) - 1


def zero_order_hold(stamps_ns: NDArray[np.int64], values: Array, grid: NDArray[np.int64]) -> Array:
    """``values`` (samples x ...) stamped ``stamps_ns``, held onto ``grid``; NaN before the
    first sample. Samples are sorted by stamp first (stable: ties keep their order, and the
    later of two equal stamps wins)."""
    order = np.argsort(stamps_ns, kind="stable")
    stamps, values = stamps_ns[order], values[order]
    index = hold_indices(stamps, grid)
    out = np.full((grid.shape[0], *values.shape[1:]), np.nan)
    known = index >= 0
    if values.shape[0]:
        out[known] = values[index[known]]
    return out


def sample_age_s(stamps_ns: NDArray[np.int64], grid: NDArray[np.int64]) -> Array:
    """How old the held sample is at each grid time, in seconds (NaN before the first)."""
    stamps = np.sort(stamps_ns)
    index = hold_indices(stamps, grid)
    out = np.full(grid.shape[0], np.nan)
    known = index >= 0
    out[known] = (grid[known] - stamps[index[known]]) * 1e-9
    return out
