"""What a lockstep input must hold, checked on every message before it is used: each check
returns why a decoded value is refused, or None. A sign is exactly +1 or -1 on every axis in
use (what the ideal coarse sensor sends); an edge whose sensing model is a dead zone may also
send 0, and one whose model may deliver nothing at a step (dropout, event-triggered sending,
a transport delay) sends the hold marker, NaN on every axis, instead. Every pose, measurement
and command is finite."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Decode = Callable[[bytes], tuple[int, int, Any]]  # a message's bytes -> (sec, nanosec, value)
Check = Callable[[Any], str | None]  # why a decoded value is refused, or None
# The values a publisher encodes (its codec's encode arguments: sec, nanosec, payload...)
# -> (sec, nanosec, value) as Decode gives them from the bytes: in-process, no CDR.
FromValues = Callable[..., tuple[int, int, Any]]


def signs_problem(values: Sequence[float]) -> str | None:
    """Why ``values`` are not binary signs (sign(z - z*) is +1 or -1 per axis)."""
    for axis, value in enumerate(values, start=1):
        if value != 1.0 and value != -1.0:
            return f"a sign of {value!r} on axis {axis}, not +1 or -1"
    return None


@dataclass(frozen=True)
class SignAlphabet:
    """What an edge's sensing model may send: +-1 always, 0 (``zero``: a dead zone), the
    hold marker (``hold``: NaN on every axis, "nothing new, hold the last value")."""

    zero: bool = False
    hold: bool = False

    def problem(self, values: Sequence[float]) -> str | None:
        """Why ``values`` cannot come from this edge's model."""
        if self.hold and all(math.isnan(v) for v in values):
            return None
        for axis, value in enumerate(values, start=1):
            if value == 1.0 or value == -1.0 or (self.zero and value == 0.0):
                continue
            return f"a sign of {value!r} on axis {axis}, not {self.describe()}"
        return None

    def describe(self) -> str:
        allowed = "+1, 0 or -1" if self.zero else "+1 or -1"
        return allowed + (" (or NaN on every axis: hold)" if self.hold else "")

    def check(self) -> Callable[[Sequence[float]], str | None]:
        """The input check of an edge's sign topic (the ideal sign's when nothing else)."""
        return signs_problem if self == SignAlphabet() else self.problem


def held_signs(held: Array | None, received: Array) -> Array:
    """What the agents use: each edge's received value (rows of ``received``, one per edge),
    or, where a row is the hold marker (NaN), the value it held before (``held``)."""
    hold = np.isnan(received[:, 0])
    if not hold.any():
        return received
    if held is None:
        raise ValueError("a hold marker before any sample of the edge was received")
    return np.where(hold[:, None], held, received)


def finite_problem(values: Sequence[float]) -> str | None:
    """Why ``values`` cannot be integrated (a NaN or an infinity)."""
    for axis, value in enumerate(values, start=1):
        if not math.isfinite(value):
            return f"a value of {value!r} on axis {axis}, not finite"
    return None
