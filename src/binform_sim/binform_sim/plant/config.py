"""The plant simulator's ROS parameters: every agent's plant, initial state and disturbance.

That is all the plant simulator knows: no graph, no z*, no controller. Written and read by
the one codec of every node (:mod:`binform_common.codec`)."""

from __future__ import annotations

from dataclasses import dataclass

from binform_common.codec import FLOAT, INT, IfPresent, Matrix, Numbered, Record, choice
from binform_common.discretize import Array
from binform_common.exosystem import Exosystem
from binform_common.plant_model import PLANT_FAMILIES, PlantModel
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


_AGENT_PLANT = Record(
    PlantModel,
    {"family": ("family", choice(PLANT_FAMILIES)), **{n: (n, FLOAT) for n in ("a", "b", "c")}},
)
_DISTURBANCE = IfPresent(
    Record(Exosystem, {n: (n, Matrix()) for n in ("phi", "gamma", "w0")}), "phi"
)


def _per_agent(cfg: PlantSimConfig) -> str | None:
    if cfg.xi0.shape != cfg.x0.shape:
        return f"xi0 has shape {cfg.xi0.shape}; expected that of x0, {cfg.x0.shape}"
    if len(cfg.models) != cfg.n:
        return f"agents is {len(cfg.models)}; x0 has {cfg.n} rows (one per agent)"
    return None


CODEC = Record(
    PlantSimConfig,
    {
        "dt": ("dt", FLOAT),
        "steps": ("steps", INT),
        "x0": ("x0", Matrix()),
        "xi0": ("xi0", Matrix()),
        "models": ("", Numbered("agent_{}", _AGENT_PLANT, count="agents")),
        "disturbances": ("", Numbered("agent_{}.disturbance", _DISTURBANCE, count="agents")),
    },
    written={"agents": (lambda cfg: cfg.n, INT)},
    check=_per_agent,
)


# PlantSimConfig -> flat parameters, and back (ParameterError names a missing parameter or a value
# out of its domain)
to_parameters = CODEC.to_parameters
from_parameters = CODEC.from_parameters
