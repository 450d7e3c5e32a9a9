"""The scenario model: a validated run description and exactly what each node may know of it.

:mod:`binform_sim.scenario.reading` builds a :class:`Scenario` from YAML, collecting every
structural problem (field, what is wrong, how to fix it);
:mod:`binform_sim.scenario.validation` then checks what the paper's results need. Either
step raises :class:`ScenarioError` listing all problems at once.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any, Literal

from binform_agent.controller import AgentConfig
from binform_agent.rejection import (
    InternalModelRejection,
    NoRejection,
    ObserverRejection,
    Rejection,
    Variant,
)
from binform_agent.velocity import VelocitySource
from binform_common.discretize import Array
from binform_common.exosystem import Exosystem, InternalModel
from binform_common.inputs import SignAlphabet
from binform_common.plant_model import PlantModel
from binform_sensor.models import SensingConfig
from binform_sensor.parameters import SensorConfig
from binform_sensor.quantizer import Ends0, edge_ends
from binform_sim.plant.config import PlantSimConfig
from binform_sim.scenario.graph import Edge, incidence_matrix
from binform_sim.scenario.realtime import RealtimeRates, default_rates

KnownTo = Literal["leader", "all"]


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a scenario: where, what, and how to fix it."""

    field: str
    message: str
    fix: str = ""

    def __str__(self) -> str:
        return f"{self.field}: {self.message}" + (f" Fix: {self.fix}" if self.fix else "")


class ScenarioError(ValueError):
    """A scenario that must not run; ``problems`` lists every reason."""

    def __init__(self, source: str, problems: list[Problem]):
        self.source = source
        self.problems = problems = list(dict.fromkeys(problems))  # each problem once
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(
            f"{source}: invalid scenario ({len(problems)} problem"
            f"{'s' if len(problems) != 1 else ''}):\n{lines}"
        )


@dataclass(frozen=True)
class AgentDisturbance:
    """Agent i's disturbance exosystem (plant side) and its internal model's gain and state."""

    exosystem: Exosystem
    g: Array
    theta0: Array

    def internal_model(self) -> InternalModel:
        """(Phi^d_i, Gamma^d_i, G^d_i, theta_i(0)): what the agent's rejection runs."""
        return InternalModel.of(self.exosystem, self.g, self.theta0)


@dataclass(frozen=True)
class Scenario:
    """A validated run description. Agents are 1-based in every user-facing place."""

    name: str
    description: str
    p: int
    n: int
    edges: list[Edge]
    z_star: Array
    x0: Array
    xi0: Array
    plants: tuple[PlantModel, ...]
    known_to: KnownTo
    leader: int | None
    velocity: Exosystem
    follower_g: Array
    eta0: dict[int, Array]
    disturbances: tuple[AgentDisturbance | None, ...]
    variant: Variant
    observer_gain: tuple[Array, ...]
    xi_hat0: Array
    dt: float
    duration: float
    require_guarantee: bool = True
    sensing: SensingConfig | None = None  # None: the ideal sign, every step, on every edge
    realtime: RealtimeRates | None = None  # binform run --mode realtime (scenario.realtime)
    document: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def rates(self) -> RealtimeRates:
        """The realtime rates (the scenario's ``realtime:`` section, or its defaults)."""
        return self.realtime if self.realtime is not None else default_rates(self.dt)

    @property
    def m(self) -> int:
        return len(self.edges)

    @property
    def steps(self) -> int:
        """Number of integration steps K; samples are k = 0..K."""
        return int(round(self.duration / self.dt))

    @property
    def heads(self) -> Ends0:
        """Every edge's head as a 0-based agent index (edge k = ``edges[k]``)."""
        return edge_ends(*self._ends())[0]

    @property
    def tails(self) -> Ends0:
        """Every edge's tail as a 0-based agent index."""
        return edge_ends(*self._ends())[1]

    def _ends(self) -> tuple[list[int], list[int]]:
        return [h for h, _ in self.edges], [t for _, t in self.edges]

    @property
    def incidence(self) -> Array:
        return incidence_matrix(self.n, self.edges)

    def knows_velocity(self, agent: int) -> bool:
        return self.known_to == "all" or agent == self.leader

    @functools.cached_property
    def _own_edges(self) -> tuple[list[tuple[int, float]], ...]:
        """Each agent's (0-based edge, b_ik) in edge order: B's nonzero entries by row, read
        off the edges in O(M) (no dense B)."""
        own: tuple[list[tuple[int, float]], ...] = tuple([] for _ in range(self.n))
        for k, (head, tail) in enumerate(self.edges):
            own[head - 1].append((k, 1.0))
            own[tail - 1].append((k, -1.0))
        return own

    def agent_config(self, agent: int) -> AgentConfig:
        """Exactly what agent ``agent`` (1-based) may know, and nothing more."""
        pairs = self._own_edges[agent - 1]
        own = tuple(k for k, _ in pairs)
        source: VelocitySource = (
            self.velocity
            if self.knows_velocity(agent)
            else InternalModel.of(self.velocity, self.follower_g, self.eta0[agent])
        )
        return AgentConfig(
            index=agent,
            dt=self.dt,
            edges=tuple(k + 1 for k in own),
            incidence=tuple(b for _, b in pairs),
            velocity=source,
            rejection=self.rejection(agent),
            signs=self.sign_alphabets(own),
        )

    def sign_alphabets(self, edges: tuple[int, ...]) -> tuple[SignAlphabet, ...]:
        """What the sensing models of ``edges`` (0-based) may send; () without sensing."""
        if self.sensing is None:
            return ()
        models = [self.sensing.edges[k] for k in edges]
        return tuple(SignAlphabet(zero=e.may_send_zero, hold=e.may_hold) for e in models)

    def rejection(self, agent: int) -> Rejection:
        """Agent ``agent``'s disturbance-rejection strategy (controller.variant)."""
        dist = self.disturbances[agent - 1]
        if dist is None or self.variant == "plain":
            return NoRejection()
        if self.variant == "internal_model":
            return InternalModelRejection(dist.internal_model())
        return ObserverRejection(
            model=dist.internal_model(),
            h=self.observer_gain[agent - 1],
            plant=self.plants[agent - 1],
            xi_hat0=self.xi_hat0[agent - 1],
        )

    def sensor_config(self) -> SensorConfig:
        """What the coarse sensor knows: the edges and z*."""
        return SensorConfig(
            n=self.n,
            dt=self.dt,
            heads=tuple(h for h, _ in self.edges),
            tails=tuple(t for _, t in self.edges),
            z_star=self.z_star,
            sensing=self.sensing,
        )

    def plant_config(self) -> PlantSimConfig:
        """What the plant simulator knows: every plant, initial state and disturbance (no
        graph, no z*, no controller)."""
        return PlantSimConfig(
            dt=self.dt,
            steps=self.steps,
            x0=self.x0,
            xi0=self.xi0,
            models=self.plants,
            disturbances=tuple(d.exosystem if d else None for d in self.disturbances),
        )
