"""The plant simulator's ROS parameters: every agent's plant, initial state and disturbance.

That is all the plant simulator knows: no graph, no z*, no controller."""

from __future__ import annotations

from dataclasses import dataclass

from binform_common.discretize import Array
from binform_common.exosystem import Exosystem
from binform_common.parameters import Flat, get_matrix, put_matrix
from binform_common.plant_model import PlantModel
from binform_sim.plant.dynamics import AgentPlant


@dataclass(frozen=True)
class PlantSimConfig:
    dt: float
    steps: int
    x0: Array  # (N, p)
    xi0: Array  # (N, p)
    models: tuple[PlantModel, ...]
    disturbances: tuple[Exosystem | None, ...]

    @property
    def n(self) -> int:
        return int(self.x0.shape[0])

    @property
    def p(self) -> int:
        return int(self.x0.shape[1])

    def plants(self) -> list[AgentPlant]:
        return [
            AgentPlant(model=m, p=self.p, dt=self.dt, disturbance=d)
            for m, d in zip(self.models, self.disturbances)
        ]


def to_parameters(cfg: PlantSimConfig) -> Flat:
    out: Flat = {"dt": float(cfg.dt), "steps": cfg.steps, "agents": cfg.n}
    put_matrix(out, "x0", cfg.x0)
    put_matrix(out, "xi0", cfg.xi0)
    for i, (model, dist) in enumerate(zip(cfg.models, cfg.disturbances), start=1):
        key = f"agent_{i}"
        out.update(
            {
                f"{key}.family": model.family,
                f"{key}.a": float(model.a),
                f"{key}.b": float(model.b),
                f"{key}.c": float(model.c),
            }
        )
        if dist is not None:
            for name in ("phi", "gamma", "w0"):
                put_matrix(out, f"{key}.disturbance.{name}", getattr(dist, name))
    return out


def from_parameters(params: Flat) -> PlantSimConfig:
    n = int(params["agents"])
    models, disturbances = [], []
    for i in range(1, n + 1):
        key = f"agent_{i}"
        models.append(
            PlantModel(
                family=params[f"{key}.family"],
                a=float(params[f"{key}.a"]),
                b=float(params[f"{key}.b"]),
                c=float(params[f"{key}.c"]),
            )
        )
        disturbances.append(
            Exosystem(
                **{
                    name: get_matrix(params, f"{key}.disturbance.{name}")
                    for name in ("phi", "gamma", "w0")
                }
            )
            if f"{key}.disturbance.phi" in params
            else None
        )
    return PlantSimConfig(
        dt=float(params["dt"]),
        steps=int(params["steps"]),
        x0=get_matrix(params, "x0"),
        xi0=get_matrix(params, "xi0"),
        models=tuple(models),
        disturbances=tuple(disturbances),
    )
