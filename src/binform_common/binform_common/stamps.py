"""Simulation time of step k as an exact integer number of nanoseconds."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

NS_PER_S = 1_000_000_000
MAX_STAMP_S = 2**31 - 1  # a ROS stamp's sec is an int32: about 68 years


def step_ns(dt: float) -> int:
    """dt in whole nanoseconds; ValueError if dt is not a whole number of ns, or not a time
    a stamp holds (more than MAX_STAMP_S, infinite, NaN)."""
    exact = dt * NS_PER_S
    if not (math.isfinite(exact) and abs(exact) <= MAX_STAMP_S * NS_PER_S):
        raise ValueError(f"dt = {dt!r} s is more than a stamp holds ({MAX_STAMP_S} s)")
    ns = round(exact)
    if ns <= 0 or abs(ns - dt * NS_PER_S) > 1e-6 * max(1.0, dt * NS_PER_S):
        raise ValueError(f"dt = {dt!r} s is not a whole number of nanoseconds")
    return ns


def stamp_of(step: int, dt_ns: int) -> tuple[int, int]:
    """(sec, nanosec) of t_k = k dt."""
    return divmod(step * dt_ns, NS_PER_S)


def step_of(sec: int, nanosec: int, dt_ns: int) -> int:
    """k from the stamp of t_k (inverse of :func:`stamp_of`)."""
    return (sec * NS_PER_S + nanosec) // dt_ns


def seconds(stamps_ns: NDArray[np.int64]) -> NDArray[np.float64]:
    """Stamps in ns as times in s: the one conversion, so that a bag's t and the reference
    run's t_k = k dt (as ``k * step_ns(dt)``) agree bit for bit."""
    return np.asarray(np.asarray(stamps_ns, dtype=np.int64) * 1e-9, dtype=np.float64)
