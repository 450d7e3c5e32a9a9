"""The scenario model: one YAML file describes a run; :func:`load_scenario` reads and checks it.

Reading collects every structural problem (unknown keys, wrong types and shapes) with the
field it is in and how to fix it; :mod:`binform_sim.validation` then checks what the paper's
results need. Either step raises :class:`ScenarioError` listing all problems at once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeVar

import numpy as np
import yaml
from numpy.typing import NDArray

from binform_agent.controller import VARIANTS, AgentConfig, Variant
from binform_agent.disturbance_model import DisturbanceModel, ObserverModel
from binform_agent.plant_model import PLANT_FAMILIES, PlantModel
from binform_agent.velocity_model import InternalModelVelocity, KnownVelocity
from binform_sim import values
from binform_sim.graph import Edge, edges_from_incidence, formation_from_offsets, incidence_matrix
from binform_common.stamps import step_ns
from binform_sensor.parameters import SensorConfig
from binform_sim.plant import Disturbance
from binform_sim.plant_parameters import PlantSimConfig

Array = NDArray[np.float64]
T = TypeVar("T")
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
        self.problems = problems
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{source}: invalid scenario ({len(problems)} problem"
                         f"{'s' if len(problems) != 1 else ''}):\n{lines}")


@dataclass(frozen=True)
class AgentDisturbance:
    """Agent i's disturbance exosystem (plant side) and its internal model gain/state."""

    exosystem: Disturbance
    g: Array
    theta0: Array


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
    velocity: KnownVelocity
    follower_g: Array
    eta0: dict[int, Array]
    disturbances: tuple[AgentDisturbance | None, ...]
    variant: Variant
    observer_gain: tuple[Array, ...]
    xi_hat0: Array
    dt: float
    duration: float
    require_guarantee: bool = True
    document: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def m(self) -> int:
        return len(self.edges)

    @property
    def steps(self) -> int:
        """Number of integration steps K; samples are k = 0..K."""
        return int(round(self.duration / self.dt))

    @property
    def incidence(self) -> Array:
        return incidence_matrix(self.n, self.edges)

    def knows_velocity(self, agent: int) -> bool:
        return self.known_to == "all" or agent == self.leader

    def agent_config(self, agent: int) -> AgentConfig:
        """Exactly what agent ``agent`` (1-based) may know, and nothing more."""
        b = self.incidence[agent - 1]
        own = tuple(int(k) for k in np.flatnonzero(b))
        v = self.velocity
        source: KnownVelocity | InternalModelVelocity
        if self.knows_velocity(agent):
            source = v
        else:
            source = InternalModelVelocity(phi=v.phi, gamma=v.gamma, g=self.follower_g,
                                           eta0=self.eta0[agent])
        dist = self.disturbances[agent - 1]
        model = observer = None
        if dist is not None and self.variant in ("internal_model", "observer"):
            model = DisturbanceModel(phi=dist.exosystem.phi, gamma=dist.exosystem.gamma,
                                     g=dist.g, theta0=dist.theta0)
            if self.variant == "observer":
                observer = ObserverModel(disturbance=model, h=self.observer_gain[agent - 1],
                                         plant=self.plants[agent - 1],
                                         xi_hat0=self.xi_hat0[agent - 1])
        return AgentConfig(index=agent, dt=self.dt, edges=tuple(k + 1 for k in own),
                           incidence=tuple(float(b[k]) for k in own), velocity=source,
                           variant=self.variant, disturbance=model, observer=observer)


    def sensor_config(self) -> SensorConfig:
        """What the coarse sensor knows: the edges and z*."""
        return SensorConfig(n=self.n, dt=self.dt, heads=tuple(h for h, _ in self.edges),
                            tails=tuple(t for _, t in self.edges), z_star=self.z_star)

    def plant_config(self) -> PlantSimConfig:
        """What the plant simulator knows: every plant, initial state and disturbance."""
        return PlantSimConfig(dt=self.dt, steps=self.steps, x0=self.x0, xi0=self.xi0,
                              models=self.plants,
                              disturbances=tuple(d.exosystem if d else None
                                                 for d in self.disturbances))


class _Reader:
    """Walks the YAML tree, converting values and recording problems instead of stopping."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []

    def problem(self, where: str, message: str, fix: str = "") -> None:
        self.problems.append(Problem(where, message, fix))

    def section(self, doc: Any, where: str, allowed: set[str], required: bool = False) -> dict:
        if doc is None:
            if required:
                self.problem(where, "is missing.", f"add a '{where}:' section")
            return {}
        if not isinstance(doc, dict):
            self.problem(where, f"must be a mapping, got {type(doc).__name__}.")
            return {}
        for key in doc:
            if key not in allowed:
                self.problem(f"{where}.{key}", "is not a known field.",
                             f"use one of: {', '.join(sorted(allowed))}")
        return doc

    def value(self, doc: dict, key: str, where: str, convert: Callable[[Any], T],
              default: Any = ..., fix: str = "") -> T | None:
        path = f"{where}.{key}" if where else key
        if key not in doc or doc[key] is None:
            if default is ...:
                self.problem(path, "is missing.", fix or f"set {path}")
                return None
            raw = default
        else:
            raw = doc[key]
        try:
            return convert(raw)
        except (ValueError, TypeError) as exc:
            self.problem(path, f"{exc}.", fix)
            return None


def _positive(value: Any) -> float:
    number = values.scalar(value)
    if number <= 0:
        raise ValueError(f"must be positive, got {number}")
    return number


def _non_negative(value: Any) -> float:
    number = values.scalar(value)
    if number < 0:
        raise ValueError(f"must not be negative, got {number}")
    return number


def _whole(low: int, high: int | None = None) -> Callable[[Any], int]:
    def convert(value: Any) -> int:
        number = values.scalar(value)
        if number != int(number) or number < low or (high is not None and number > high):
            bound = f"from {low} to {high}" if high is not None else f"at least {low}"
            raise ValueError(f"must be a whole number {bound}, got {value!r}")
        return int(number)
    return convert


def _choice(options: tuple[str, ...]) -> Callable[[Any], str]:
    def convert(value: Any) -> str:
        if value not in options:
            raise ValueError(f"must be one of {', '.join(options)}, got {value!r}")
        return str(value)
    return convert


def _agent_overrides(r: _Reader, doc: dict, where: str, n: int, allowed: set[str]) -> dict:
    """The ``per_agent: {i: {...}}`` block: 1-based agent keys, each a partial section."""
    raw = doc.get("per_agent") or {}
    if not isinstance(raw, dict):
        r.problem(f"{where}.per_agent", "must map agent numbers to settings.")
        return {}
    result = {}
    for key, override in raw.items():
        if not isinstance(key, int) or not 1 <= key <= n:
            r.problem(f"{where}.per_agent.{key}", f"names no agent (agents are 1..{n}).",
                      f"use agent numbers from 1 to {n}")
            continue
        result[key] = r.section(override, f"{where}.per_agent.{key}", allowed)
    return result


def parse_scenario(doc: Any, source: str = "<scenario>") -> Scenario:
    """Build a :class:`Scenario` from a parsed YAML document and validate it."""
    from binform_sim.validation import validate  # noqa: PLC0415 - validation imports Scenario

    r = _Reader()
    top = r.section(doc, "scenario", {"name", "description", "dimension", "agents", "graph",
                                      "formation", "initial", "plant", "reference_velocity",
                                      "disturbance", "controller", "time", "validation"},
                    required=True)
    if not top:
        raise ScenarioError(source, r.problems or [Problem("scenario", "is empty.")])
    name = str(top.get("name") or Path(source).stem)
    p = r.value(top, "dimension", "", _whole(1, 3), fix="set dimension: 1, 2 or 3 (p)")
    n = r.value(top, "agents", "", _whole(2), fix="set agents: N, the number of agents (N >= 2)")
    if p is None or n is None:
        raise ScenarioError(source, r.problems)

    graph = r.section(top.get("graph"), "graph", {"edges", "incidence"}, required=True)
    edges = _read_edges(r, graph, n)
    m = len(edges)

    formation = r.section(top.get("formation"), "formation", {"z_star", "positions"},
                          required=True)
    z_star = None
    if "z_star" in formation and "positions" in formation:
        r.problem("formation", "gives both z_star and positions.", "keep one of them")
    elif "positions" in formation:
        x_star = r.value(formation, "positions", "formation",
                         lambda v: values.matrix(v, n, p))
        z_star = formation_from_offsets(edges, x_star) if x_star is not None and edges else None
    else:
        z_star = r.value(formation, "z_star", "formation", lambda v: values.matrix(v, m, p),
                         fix=f"give one [{', '.join(['dx', 'dy', 'dz'][:p])}] per edge, "
                             f"{m} in all, in edge order")

    initial = r.section(top.get("initial"), "initial", {"x", "xi"}, required=True)
    x0 = r.value(initial, "x", "initial", lambda v: values.matrix(v, n, p),
                 fix=f"give one position per agent: {n} rows of {p}")
    xi0 = r.value(initial, "xi", "initial", lambda v: _rows(v, n, p), default=0.0)

    plants = _read_plants(r, top.get("plant"), n)
    velocity = _read_velocity(r, top.get("reference_velocity"), n, p)
    disturbances = _read_disturbances(r, top.get("disturbance"), n, p)

    controller = r.section(top.get("controller"), "controller",
                           {"variant", "observer_gain", "xi_hat0"})
    variant = r.value(controller, "variant", "controller", _choice(VARIANTS), default="plain")
    gains = _per_agent_matrix(r, controller, "observer_gain", "controller", n, p, default=50.0)
    xi_hat0 = r.value(controller, "xi_hat0", "controller", lambda v: _rows(v, n, p),
                      default=0.0)

    timing = r.section(top.get("time"), "time", {"dt", "duration"}, required=True)
    dt = r.value(timing, "dt", "time", _positive, fix="set time.dt, e.g. 0.001 (seconds)")
    duration = r.value(timing, "duration", "time", _positive,
                       fix="set time.duration in seconds, e.g. 30")
    if dt is not None:
        try:
            step_ns(dt)
        except ValueError as exc:
            r.problem("time.dt", f"{exc}; stamps carry whole nanoseconds.",
                      "use a dt such as 0.001 or 2.5e-4")
    if dt is not None and duration is not None:
        steps = duration / dt
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            r.problem("time.duration", f"is not a whole number of steps of dt={dt} "
                      f"({steps:.6g} steps).", "make duration a multiple of dt")
    checks = r.section(top.get("validation"), "validation", {"require_guarantee"})
    require = checks.get("require_guarantee", True)
    if not isinstance(require, bool):
        r.problem("validation.require_guarantee", "must be true or false.")

    if r.problems:
        raise ScenarioError(source, r.problems)
    assert velocity is not None and variant is not None
    scenario = Scenario(
        name=name, description=str(top.get("description") or "").strip(), p=p, n=n,
        edges=edges, z_star=z_star, x0=x0, xi0=xi0, plants=plants,
        known_to=velocity["known_to"], leader=velocity["leader"], velocity=velocity["exo"],
        follower_g=velocity["g"], eta0=velocity["eta0"], disturbances=disturbances,
        variant=variant, observer_gain=gains, xi_hat0=xi_hat0, dt=dt, duration=duration,
        require_guarantee=bool(require), document=doc)
    problems = validate(scenario)
    if problems:
        raise ScenarioError(source, problems)
    return scenario


def _rows(value: Any, n: int, p: int) -> Array:
    """(n, p) from a matrix, one row repeated, or a scalar repeated."""
    a = values.array(value)
    if a.ndim == 0:
        return np.full((n, p), float(a))
    if a.shape == (p,):
        return np.tile(a, (n, 1))
    if a.shape != (n, p):
        raise ValueError(f"expected {n} rows of {p} numbers (or one number), got shape "
                         f"{'x'.join(map(str, a.shape))}")
    return a


def _read_edges(r: _Reader, graph: dict, n: int) -> list[Edge]:
    if "edges" in graph and "incidence" in graph:
        r.problem("graph", "gives both edges and incidence.", "keep one of them")
        return []
    if "incidence" in graph:
        try:
            b = values.array(graph["incidence"])
            if b.ndim != 2 or b.shape[0] != n:
                raise ValueError(f"must be an {n} x M matrix (one row per agent)")
            return edges_from_incidence(b)
        except ValueError as exc:
            r.problem("graph.incidence", f"{exc}.", "each column has one +1 (head) and one -1")
            return []
    raw = graph.get("edges")
    if not isinstance(raw, list) or not raw:
        r.problem("graph.edges", "is missing or empty.",
                  "list edges as [head, tail] pairs of agent numbers: z_k = x_head - x_tail")
        return []
    edges: list[Edge] = []
    for k, pair in enumerate(raw, start=1):
        where = f"graph.edges[{k}]"
        if not (isinstance(pair, list) and len(pair) == 2 and all(isinstance(a, int)
                                                                   for a in pair)):
            r.problem(where, f"must be [head, tail], got {pair!r}.")
            continue
        head, tail = pair
        bad = [a for a in pair if not 1 <= a <= n]
        if bad:
            r.problem(where, f"names agent {bad[0]}, which does not exist (agents are 1..{n}).",
                      f"use agent numbers 1..{n} or raise 'agents'")
        elif head == tail:
            r.problem(where, f"joins agent {head} to itself.", "remove the self-loop")
        elif (head, tail) in edges or (tail, head) in edges:
            r.problem(where, f"repeats the edge between agents {head} and {tail}.",
                      "list each pair once")
        else:
            edges.append((head, tail))
    return edges


_PLANT_KEYS = {"model", "a", "b", "c"}


def _read_plants(r: _Reader, doc: Any, n: int) -> tuple[PlantModel, ...]:
    base = r.section(doc, "plant", _PLANT_KEYS | {"per_agent"})
    overrides = _agent_overrides(r, base, "plant", n, _PLANT_KEYS)
    plants = []
    for i in range(1, n + 1):
        merged = {**{k: v for k, v in base.items() if k != "per_agent"}, **overrides.get(i, {})}
        where = f"plant.per_agent.{i}" if i in overrides else "plant"
        family = r.value(merged, "model", where, _choice(PLANT_FAMILIES), default="linear")
        a = r.value(merged, "a", where, _positive, default=1.0)
        b = r.value(merged, "b", where, _positive, default=1.0)
        c = r.value(merged, "c", where, _non_negative, default=0.0)
        plants.append(PlantModel(family=family or "linear", a=a or 1.0, b=b or 1.0, c=c or 0.0))
    return tuple(plants)


def _read_velocity(r: _Reader, doc: Any, n: int, p: int) -> dict | None:
    where = "reference_velocity"
    v = r.section(doc, where, {"known_to", "leader", "Phi", "Gamma", "w0", "G", "eta0"},
                  required=True)
    if not v:
        return None
    known_to = r.value(v, "known_to", where, _choice(("leader", "all")), default="leader")
    leader = None
    if known_to == "leader":
        leader = r.value(v, "leader", where, _whole(1, n),
                         fix="name the agent that knows v*, e.g. leader: 1")
    exo = _read_exosystem(r, v, where, p, "w^v(0)")
    if exo is None:
        return None
    w0, phi, gamma, g = exo
    eta0 = _per_agent_vector(r, v, "eta0", where, n, w0.shape[0])
    if eta0 is None:
        return None
    return {"known_to": known_to, "leader": leader, "g": g, "eta0": eta0,
            "exo": KnownVelocity(phi=phi, gamma=gamma, w0=w0)}


def _read_exosystem(r: _Reader, doc: dict, where: str, p: int,
                    state: str) -> tuple[Array, Array, Array, Array] | None:
    """(w0, Phi, Gamma, G) of an exosystem w' = Phi w, output Gamma w, with its internal
    model's gain G (default Gamma^T); None (problems recorded) if any is unusable."""
    w0 = r.value(doc, "w0", where, values.array, fix=f"give the exosystem's initial state {state}")
    if w0 is None or w0.ndim != 1:
        if w0 is not None:
            r.problem(f"{where}.w0", "must be a vector.")
        return None
    q = w0.shape[0]
    phi = r.value(doc, "Phi", where, lambda x: values.matrix(x, q, q), default=0.0)
    gamma = r.value(doc, "Gamma", where, lambda x: values.matrix(x, p, q),
                    default=np.eye(p).tolist() if q == p else ...)
    g = r.value(doc, "G", where, lambda x: values.matrix(x, q, p),
                default=gamma.T.tolist() if gamma is not None else 0.0)
    if phi is None or gamma is None or g is None:
        return None
    return w0, phi, gamma, g


def _per_agent_vector(r: _Reader, doc: dict, key: str, where: str, n: int,
                      size: int) -> dict[int, Array] | None:
    """A vector for every agent: one vector (or scalar) for all, or a list of N vectors."""
    raw = doc.get(key, 0.0)
    try:
        a = values.array(raw)
        if a.ndim == 2:
            if a.shape != (n, size):
                raise ValueError(f"expected {n} rows of {size} numbers")
            return {i: a[i - 1] for i in range(1, n + 1)}
        single = values.vector(raw, size)
        return {i: single.copy() for i in range(1, n + 1)}
    except ValueError as exc:
        r.problem(f"{where}.{key}", f"{exc}.")
        return None


def _per_agent_matrix(r: _Reader, doc: dict, key: str, where: str, n: int, p: int,
                      default: float) -> tuple[Array, ...]:
    raw = doc.get(key, default)
    try:
        return tuple(values.matrix(raw, p, p) for _ in range(n))
    except ValueError as exc:
        r.problem(f"{where}.{key}", f"{exc}.", f"give a number (times I_{p}) or a {p}x{p} matrix")
        return tuple(np.eye(p) for _ in range(n))


_DISTURBANCE_KEYS = {"Phi", "Gamma", "w0", "G", "theta0"}


def _read_disturbances(r: _Reader, doc: Any, n: int, p: int) -> tuple[AgentDisturbance | None,
                                                                       ...]:
    if doc is None:
        return tuple(None for _ in range(n))
    base = r.section(doc, "disturbance", _DISTURBANCE_KEYS | {"per_agent"})
    overrides = _agent_overrides(r, base, "disturbance", n, _DISTURBANCE_KEYS)
    result: list[AgentDisturbance | None] = []
    for i in range(1, n + 1):
        merged = {**{k: v for k, v in base.items() if k != "per_agent"}, **overrides.get(i, {})}
        where = f"disturbance.per_agent.{i}" if i in overrides else "disturbance"
        exo = _read_exosystem(r, merged, where, p, "w^d_i(0)")
        theta0 = r.value(merged, "theta0", where,
                         lambda x: values.vector(x, exo[0].shape[0]) if exo else None,
                         default=0.0)
        if exo is None or theta0 is None:
            result.append(None)
            continue
        w0, phi, gamma, g = exo
        result.append(AgentDisturbance(Disturbance(phi=phi, gamma=gamma, w0=w0), g, theta0))
    return tuple(result)


def load_scenario(path: str | Path) -> Scenario:
    """Read, parse and validate a scenario file; raises ScenarioError naming every problem."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(str(path), [Problem("file", "does not exist.",
                                                "pass the path of a scenario YAML file")])
    try:
        doc = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "file"
        reason = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError(str(path), [Problem(where, f"is not valid YAML: {reason}.",
                                                "fix the YAML syntax there")]) from exc
    return parse_scenario(doc, str(path))
