"""The coarse sensor's ROS parameters: the edge list, z*, and (when the scenario has a
``sensing:`` section) every edge's sensing model and the seed. It is the only node that
knows z*."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from binform_common.parameters import Flat, ParameterError, get_matrix, put_matrix
from binform_sensor.models import BAND_CHOICES, QUANTIZERS, EdgeModel, SensingConfig

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SensorConfig:
    n: int
    dt: float
    heads: tuple[int, ...]  # 1-based agents, edge k = (heads[k-1], tails[k-1])
    tails: tuple[int, ...]
    z_star: Array  # (M, p)
    sensing: SensingConfig | None = None  # None: the ideal sign on every edge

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
    if cfg.sensing is not None:
        edges = cfg.sensing.edges
        out["sensing.seed"] = int(cfg.sensing.seed)
        out["sensing.quantizer"] = [e.quantizer for e in edges]
        out["sensing.band_choice"] = [e.band_choice for e in edges]
        for name in ("delta", "noise", "band", "dropout"):
            out[f"sensing.{name}"] = [float(getattr(e, name)) for e in edges]
        out["sensing.delay_min"] = [int(e.delay[0]) for e in edges]
        out["sensing.delay_max"] = [int(e.delay[1]) for e in edges]
        out["sensing.heartbeat"] = [int(e.heartbeat) for e in edges]
    return out


def _sensing(params: Flat, m: int) -> SensingConfig | None:
    if "sensing.seed" not in params:
        return None
    names = ("quantizer", "band_choice", "delta", "noise", "band", "dropout")
    columns = {name: list(params[f"sensing.{name}"]) for name in names}
    for name in ("delay_min", "delay_max", "heartbeat"):
        columns[name] = list(params[f"sensing.{name}"])
    for name, values in columns.items():
        if len(values) != m:
            raise ParameterError(f"sensing.{name} has {len(values)} entries; expected {m}")
    for name, options in (("quantizer", QUANTIZERS), ("band_choice", BAND_CHOICES)):
        for value in columns[name]:
            if value not in options:
                raise ParameterError(
                    f"sensing.{name} holds {value!r}; expected one of {', '.join(options)}"
                )
    edges = tuple(
        EdgeModel(
            quantizer=columns["quantizer"][k],
            delta=float(columns["delta"][k]),
            noise=float(columns["noise"][k]),
            band=float(columns["band"][k]),
            band_choice=columns["band_choice"][k],
            dropout=float(columns["dropout"][k]),
            delay=(int(columns["delay_min"][k]), int(columns["delay_max"][k])),
            heartbeat=int(columns["heartbeat"][k]),
        )
        for k in range(m)
    )
    return SensingConfig(seed=int(params["sensing.seed"]), edges=edges)


def from_parameters(params: Flat) -> SensorConfig:
    heads = tuple(int(h) for h in params["heads"])
    return SensorConfig(
        n=int(params["agents"]),
        dt=float(params["dt"]),
        heads=heads,
        tails=tuple(int(t) for t in params["tails"]),
        z_star=get_matrix(params, "z_star"),
        sensing=_sensing(params, len(heads)),
    )
