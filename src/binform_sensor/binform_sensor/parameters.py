"""The coarse sensor's ROS parameters: the edge list and z*. It is the only node that knows z*."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from binform_common.parameters import Flat, get_matrix, put_matrix

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SensorConfig:
    n: int
    dt: float
    heads: tuple[int, ...]  # 1-based agents, edge k = (heads[k-1], tails[k-1])
    tails: tuple[int, ...]
    z_star: Array  # (M, p)

    @property
    def p(self) -> int:
        return int(self.z_star.shape[1])


def to_parameters(cfg: SensorConfig) -> Flat:
    out: Flat = {
        "agents": cfg.n,
        "dt": float(cfg.dt),
        "heads": list(cfg.heads),
        "tails": list(cfg.tails),
    }
    put_matrix(out, "z_star", cfg.z_star)
    return out


def from_parameters(params: Flat) -> SensorConfig:
    return SensorConfig(
        n=int(params["agents"]),
        dt=float(params["dt"]),
        heads=tuple(int(h) for h in params["heads"]),
        tails=tuple(int(t) for t in params["tails"]),
        z_star=get_matrix(params, "z_star"),
    )
