"""What a lockstep input must hold, checked on every message before it is used: each check
returns why a decoded value is refused, or None. A sign is exactly +1 or -1 on every axis in
use (the coarse sensor sends nothing else); every pose, measurement and command is finite."""

from __future__ import annotations

import math
from collections.abc import Sequence


def signs_problem(values: Sequence[float]) -> str | None:
    """Why ``values`` are not binary signs (sign(z - z*) is +1 or -1 per axis)."""
    for axis, value in enumerate(values, start=1):
        if value != 1.0 and value != -1.0:
            return f"a sign of {value!r} on axis {axis}, not +1 or -1"
    return None


def finite_problem(values: Sequence[float]) -> str | None:
    """Why ``values`` cannot be integrated (a NaN or an infinity)."""
    for axis, value in enumerate(values, start=1):
        if not math.isfinite(value):
            return f"a value of {value!r} on axis {axis}, not finite"
    return None
