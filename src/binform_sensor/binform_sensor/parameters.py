"""The coarse sensor's ROS parameters: the edge list, z*, and (when the scenario has a
``sensing:`` section) every edge's sensing model and the seed. It is the only node that
knows z*. Written and read by the one codec of every node (:mod:`binform_common.codec`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from binform_common.codec import (
    FLOAT,
    INT,
    Columns,
    IfPresent,
    List,
    Matrix,
    Record,
    Scalar,
    choice,
)
from binform_sensor.models import BAND_CHOICES, MAX_SEED, QUANTIZERS, EdgeModel, SensingConfig
from binform_sensor.quantizer import Ends0, edge_ends
from binform_sensor.rules import sensing_problem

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

    @property
    def ends(self) -> tuple[Ends0, Ends0]:
        """The edges' heads and tails as 0-based index arrays."""
        return edge_ends(self.heads, self.tails)


def _edges_of(cfg: SensorConfig) -> str | None:
    m = len(cfg.heads)
    if len(cfg.tails) != m or cfg.z_star.shape[0] != m:
        return (
            f"heads ({m}), tails ({len(cfg.tails)}) and z_star ({cfg.z_star.shape[0]} rows) "
            "must have one entry per edge"
        )
    if cfg.sensing is not None and len(cfg.sensing.edges) != m:
        return f"sensing has {len(cfg.sensing.edges)} edge models; expected {m}"
    return None


_SENSING = Record(
    SensingConfig,
    {
        "seed": ("seed", Scalar(int, lambda v: None if 0 <= v <= MAX_SEED else "use 0..2^63 - 1")),
        "edges": (
            "",
            Columns(
                EdgeModel,
                {
                    "quantizer": ("quantizer", choice(QUANTIZERS)),
                    "band_choice": ("band_choice", choice(BAND_CHOICES)),
                    **{name: (name, FLOAT) for name in ("delta", "noise", "band", "dropout")},
                    "delay": (("delay_min", "delay_max"), INT),
                    "heartbeat": ("heartbeat", INT),
                },
            ),
        ),
    },
    check=sensing_problem,  # the rules the scenario's sensing: section is read by, too
)
CODEC = Record(
    SensorConfig,
    {
        "n": ("agents", INT),
        "dt": ("dt", FLOAT),
        "heads": ("heads", List(INT)),
        "tails": ("tails", List(INT)),
        "z_star": ("z_star", Matrix()),
        "sensing": ("sensing", IfPresent(_SENSING, "seed")),
    },
    check=_edges_of,
)


# SensorConfig -> flat parameters, and back (ParameterError names a missing parameter or a value
# out of its domain)
to_parameters = CODEC.to_parameters
from_parameters = CODEC.from_parameters
