"""Strictly passive agent dynamics xi' = f(xi) + g (u + d), y = h(xi) = xi (eqs. a5, d1).

Two families, both with constant input gain g = b I_p and passive output y = xi, so both
also satisfy the assumptions of the Sec. 5 observer design:

- ``linear``: f(xi) = -a xi,          storage S = |xi|^2 / (2 b), W = a |xi|^2 / b;
- ``cubic``:  f(xi) = -a xi - c xi^3,  storage S = |xi|^2 / (2 b), W >= a |xi|^2 / b.

The agent uses this model only where the paper lets it (the observer's f_i(y_i) and g_i);
the plant simulator integrates it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
PlantFamily = Literal["linear", "cubic"]
PLANT_FAMILIES: tuple[PlantFamily, ...] = ("linear", "cubic")


def drift(family: PlantFamily, a: float | Array, c: float | Array, xi: Array) -> Array:
    """f(xi) = -a xi (- c xi^3) elementwise, for one agent (a, c numbers) or a batch (a, c
    columns (B, 1)): the same operations either way, the cube as two products (a power
    may take another path for another shape)."""
    if family == "cubic":
        return -a * xi - c * (xi * xi * xi)
    return -a * xi


@dataclass(frozen=True)
class PlantModel:
    """Parameters of one agent's velocity-error dynamics."""

    family: PlantFamily = "linear"
    a: float = 1.0
    b: float = 1.0
    c: float = 0.0

    def f(self, xi: Array) -> Array:
        """Drift f(xi) of eq. a5."""
        return drift(self.family, self.a, self.c, xi)

    @property
    def g(self) -> float:
        """Constant input gain: g(xi) = b I_p."""
        return self.b

    @staticmethod
    def h(xi: Array) -> Array:
        """Passive output y = h(xi) = xi."""
        return xi
