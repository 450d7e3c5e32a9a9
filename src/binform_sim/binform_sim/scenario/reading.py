"""Reading a scenario: YAML in, a validated :class:`Scenario` out, or every problem at once.

Reading collects every structural problem (unknown keys, wrong types and shapes) with the
field it is in and how to fix it; :func:`binform_sim.scenario.validation.validate` then
checks what the paper's results need. Either step raises :class:`ScenarioError`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from binform_agent.rejection import VARIANTS
from binform_common.discretize import Array
from binform_common.exosystem import Exosystem
from binform_common.plant_model import PLANT_FAMILIES, PlantModel
from binform_common.stamps import step_ns
from binform_sensor.models import (
    BAND_CHOICES,
    MAX_SEED,
    QUANTIZERS,
    BandChoice,
    EdgeModel,
    SensingConfig,
)
from binform_sim.scenario import arrays
from binform_sim.scenario.graph import Edge, edges_from_incidence, formation_from_offsets
from binform_sim.scenario.model import AgentDisturbance, Problem, Scenario, ScenarioError
from binform_sim.scenario.realtime import FIELDS as REALTIME_FIELDS
from binform_sim.scenario.realtime import RealtimeRates, read_rates, realtime_problems
from binform_sim.scenario.text import parse_yaml, read_text
from binform_sim.scenario.validation import validate

T = TypeVar("T")
MAX_STEPS = 10**8  # about 3 hours of the reference run of the paper's scenario
MAX_AGENTS = 10**4  # read before anything per agent is built (a team of 10^30 never ends)
C = TypeVar("C", bound=str)


class _Reader:
    """Walks the YAML tree, converting values and recording problems instead of stopping."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []

    def problem(self, where: str, message: str, fix: str = "") -> None:
        self.problems.append(Problem(where, message, fix))

    def section(
        self, doc: Any, where: str, allowed: set[str], required: bool = False
    ) -> dict[str, Any]:
        if doc is None:
            if required:
                self.problem(where, "is missing.", f"add a '{where}:' section")
            return {}
        if not isinstance(doc, dict):
            self.problem(
                where,
                f"must be a mapping, got {type(doc).__name__}.",
                f"write it as 'key: value' lines under '{where.rsplit('.', 1)[-1]}:' "
                f"(fields: {', '.join(sorted(allowed))})",
            )
            return {}
        for key in doc:
            if key not in allowed:
                self.problem(
                    f"{where}.{key}",
                    "is not a known field.",
                    f"use one of: {', '.join(sorted(allowed))}",
                )
        return doc

    def value(
        self,
        doc: dict[str, Any],
        key: str,
        where: str,
        convert: Callable[[Any], T],
        default: Any = ...,
        fix: str = "",
    ) -> T | None:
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
    number = arrays.scalar(value)
    if number <= 0:
        raise ValueError(f"must be positive, got {number}")
    return number


def _non_negative(value: Any) -> float:
    number = arrays.scalar(value)
    if number < 0:
        raise ValueError(f"must not be negative, got {number}")
    return number


def _whole(low: int, high: int | None = None) -> Callable[[Any], int]:
    def convert(value: Any) -> int:
        number = arrays.scalar(value)
        out_of_range = number < low or (high is not None and number > high)
        if not math.isfinite(number) or number != int(number) or out_of_range:  # finite first
            bound = f"from {low} to {high}" if high is not None else f"at least {low}"
            raise ValueError(f"must be a whole number {bound}, got {value!r}")
        return int(number)

    return convert


def _choice(options: tuple[C, ...]) -> Callable[[Any], C]:
    def convert(value: Any) -> C:
        if value not in options:
            raise ValueError(f"must be one of {', '.join(options)}, got {value!r}")
        return options[options.index(value)]

    return convert


def _agent_overrides(
    r: _Reader, doc: dict[str, Any], where: str, n: int, allowed: set[str]
) -> dict[int, dict[str, Any]]:
    """The ``per_agent: {i: {...}}`` block: 1-based agent keys, each a partial section."""
    raw = doc.get("per_agent") or {}
    if not isinstance(raw, dict):
        r.problem(f"{where}.per_agent", "must map agent numbers to settings.")
        return {}
    result = {}
    for key, override in raw.items():
        if type(key) is not int or not 1 <= key <= n:  # a bool is not an agent number
            r.problem(
                f"{where}.per_agent.{key}",
                f"names no agent (agents are 1..{n}).",
                f"use agent numbers from 1 to {n}",
            )
            continue
        result[key] = r.section(override, f"{where}.per_agent.{key}", allowed)
    return result


def parse_scenario(doc: Any, source: str = "<scenario>") -> Scenario:
    """Build a :class:`Scenario` from a parsed YAML document and validate it."""
    r = _Reader()
    top = r.section(
        doc,
        "scenario",
        {
            "name",
            "description",
            "dimension",
            "agents",
            "graph",
            "formation",
            "initial",
            "plant",
            "reference_velocity",
            "disturbance",
            "controller",
            "time",
            "realtime",
            "validation",
            "sensing",
        },
        required=True,
    )
    if not top:
        raise ScenarioError(source, r.problems or [Problem("scenario", "is empty.")])
    name = str(top.get("name") or Path(source).stem)
    p = r.value(top, "dimension", "", _whole(1, 3), fix="set dimension: 1, 2 or 3 (p)")
    n = r.value(
        top,
        "agents",
        "",
        _whole(2, MAX_AGENTS),
        fix=f"set agents: N, the number of agents (2 <= N <= {MAX_AGENTS}; docs/performance.md "
        "has runs of up to 200)",
    )
    if p is None or n is None:
        raise ScenarioError(source, r.problems)

    graph = r.section(top.get("graph"), "graph", {"edges", "incidence"}, required=True)
    edges = _read_edges(r, graph, n)
    m = len(edges)

    formation = r.section(top.get("formation"), "formation", {"z_star", "positions"}, required=True)
    z_star = None
    if "z_star" in formation and "positions" in formation:
        r.problem("formation", "gives both z_star and positions.", "keep one of them")
    elif "positions" in formation:
        x_star = r.value(formation, "positions", "formation", lambda v: arrays.matrix(v, n, p))
        z_star = formation_from_offsets(edges, x_star) if x_star is not None and edges else None
    else:
        z_star = r.value(
            formation,
            "z_star",
            "formation",
            lambda v: arrays.matrix(v, m, p),
            fix=f"give one [{', '.join(['dx', 'dy', 'dz'][:p])}] per edge, "
            f"{m} in all, in edge order",
        )

    initial = r.section(top.get("initial"), "initial", {"x", "xi"}, required=True)
    x0 = r.value(
        initial,
        "x",
        "initial",
        lambda v: arrays.matrix(v, n, p),
        fix=f"give one position per agent: {n} rows of {p}",
    )
    xi0 = r.value(initial, "xi", "initial", lambda v: _rows(v, n, p), default=0.0)

    plants = _read_plants(r, top.get("plant"), n)
    velocity = _read_velocity(r, top.get("reference_velocity"), n, p)
    disturbances = _read_disturbances(r, top.get("disturbance"), n, p)

    controller = r.section(
        top.get("controller"), "controller", {"variant", "observer_gain", "xi_hat0"}
    )
    variant = r.value(controller, "variant", "controller", _choice(VARIANTS), default="plain")
    gains = _per_agent_matrix(r, controller, "observer_gain", "controller", n, p, default=50.0)
    xi_hat0 = r.value(controller, "xi_hat0", "controller", lambda v: _rows(v, n, p), default=0.0)

    timing = r.section(top.get("time"), "time", {"dt", "duration"}, required=True)
    dt = r.value(timing, "dt", "time", _positive, fix="set time.dt, e.g. 0.001 (seconds)")
    duration = r.value(
        timing, "duration", "time", _positive, fix="set time.duration in seconds, e.g. 30"
    )
    if dt is not None:
        try:
            step_ns(dt)
        except ValueError as exc:
            r.problem(
                "time.dt",
                f"{exc}; stamps carry whole nanoseconds.",
                "use a dt such as 0.001 or 2.5e-4",
            )
    if dt is not None and duration is not None:
        steps = duration / dt  # inf when it overflows: too many, before rounding
        if steps > MAX_STEPS:
            r.problem(
                "time.duration",
                f"is {steps:.3g} steps of dt={dt}, more than the limit of {MAX_STEPS:.0e} "
                "(the reference run makes about 10^4 steps/s, a distributed run 10^2-10^3).",
                "shorten the run or raise dt",
            )
        elif abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            r.problem(
                "time.duration",
                f"is not a whole number of steps of dt={dt} ({steps:.6g} steps).",
                "make duration a multiple of dt",
            )
    # an empty "sensing:" (null) is no section: the ideal sign, as without one
    sensing = _read_sensing(r, top["sensing"], m) if top.get("sensing") is not None else None
    rates = _read_realtime(r, top.get("realtime"), dt, duration)
    checks = r.section(top.get("validation"), "validation", {"require_guarantee"})
    require = checks.get("require_guarantee", True)
    if not isinstance(require, bool):
        r.problem("validation.require_guarantee", "must be true or false.")

    read = {
        "reference_velocity": velocity,
        "controller.variant": variant,
        "formation.z_star": z_star,
        "initial.x": x0,
        "initial.xi": xi0,
        "controller.xi_hat0": xi_hat0,
        "time.dt": dt,
        "time.duration": duration,
    }
    if not r.problems:  # a value that came out empty without a problem of its own
        for field, value in read.items():
            if value is None:
                r.problem(
                    field, "is missing or empty.", "give it as config/paper/a_leader_only.yaml does"
                )
    if r.problems:
        raise ScenarioError(source, r.problems)
    assert velocity is not None and variant is not None and z_star is not None  # for mypy
    assert x0 is not None and xi0 is not None and xi_hat0 is not None  # (checked above)
    assert dt is not None and duration is not None
    scenario = Scenario(
        name=name,
        description=str(top.get("description") or "").strip(),
        p=p,
        n=n,
        edges=edges,
        z_star=z_star,
        x0=x0,
        xi0=xi0,
        plants=plants,
        known_to=velocity["known_to"],
        leader=velocity["leader"],
        velocity=velocity["exo"],
        follower_g=velocity["g"],
        eta0=velocity["eta0"],
        disturbances=disturbances,
        variant=variant,
        observer_gain=gains,
        xi_hat0=xi_hat0,
        dt=dt,
        duration=duration,
        require_guarantee=bool(require),
        sensing=sensing,
        realtime=rates,
        document=doc,
    )
    problems = validate(scenario)
    if problems:
        raise ScenarioError(source, problems)
    return scenario


def _read_realtime(
    r: _Reader, doc: Any, dt: float | None, duration: float | None
) -> RealtimeRates | None:
    """The ``realtime:`` section (binform_sim.scenario.realtime), defaults filled in; checked
    here only if present (``binform run --mode realtime`` checks the defaults)."""
    section = r.section(doc, "realtime", set(REALTIME_FIELDS))
    if dt is None or duration is None or doc is None:
        return None
    rates, bad = read_rates(section, dt)
    for name in bad:
        r.problem(f"realtime.{name}", "must be a number.", f"set realtime.{name}, e.g. 100")
    if rates is None:
        return None
    for where, message, fix in realtime_problems(rates, duration):
        r.problem(where, message, fix)
    return rates


def _rows(value: Any, n: int, p: int) -> Array:
    """(n, p) from a matrix, one row repeated, or a scalar repeated."""
    a = arrays.array(value)
    if a.ndim == 0:
        return np.full((n, p), float(a))
    if a.shape == (p,):
        return np.tile(a, (n, 1))
    if a.shape != (n, p):
        raise ValueError(
            f"expected {n} rows of {p} numbers (or one number), got shape "
            f"{'x'.join(map(str, a.shape))}"
        )
    return a


def _read_edges(r: _Reader, graph: dict[str, Any], n: int) -> list[Edge]:
    if "edges" in graph and "incidence" in graph:
        r.problem("graph", "gives both edges and incidence.", "keep one of them")
        return []
    if "incidence" in graph:
        try:
            b = arrays.array(graph["incidence"])
            if b.ndim != 2 or b.shape[0] != n:
                raise ValueError(f"must be an {n} x M matrix (one row per agent)")
            return edges_from_incidence(b)
        except ValueError as exc:
            r.problem("graph.incidence", f"{exc}.", "each column has one +1 (head) and one -1")
            return []
    raw = graph.get("edges")
    if not isinstance(raw, list) or not raw:
        r.problem(
            "graph.edges",
            "is missing or empty.",
            "list edges as [head, tail] pairs of agent numbers: z_k = x_head - x_tail",
        )
        return []
    edges: list[Edge] = []
    for k, pair in enumerate(raw, start=1):
        where = f"graph.edges[{k}]"
        if not (isinstance(pair, list) and len(pair) == 2 and all(type(a) is int for a in pair)):
            r.problem(where, f"must be [head, tail], got {pair!r}.")
            continue
        head, tail = pair
        bad = [a for a in pair if not 1 <= a <= n]
        if bad:
            r.problem(
                where,
                f"names agent {bad[0]}, which does not exist (agents are 1..{n}).",
                f"use agent numbers 1..{n} or raise 'agents'",
            )
        elif head == tail:
            r.problem(where, f"joins agent {head} to itself.", "remove the self-loop")
        elif (head, tail) in edges or (tail, head) in edges:
            r.problem(
                where, f"repeats the edge between agents {head} and {tail}.", "list each pair once"
            )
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


def _read_velocity(r: _Reader, doc: Any, n: int, p: int) -> dict[str, Any] | None:
    where = "reference_velocity"
    v = r.section(
        doc, where, {"known_to", "leader", "Phi", "Gamma", "w0", "G", "eta0"}, required=True
    )
    if not v:
        return None
    known_to = r.value(v, "known_to", where, _choice(("leader", "all")), default="leader")
    leader = None
    if known_to == "leader":
        leader = r.value(
            v, "leader", where, _whole(1, n), fix="name the agent that knows v*, e.g. leader: 1"
        )
    exo = _read_exosystem(r, v, where, p, "w^v(0)")
    if exo is None:
        return None
    w0, phi, gamma, g = exo
    eta0 = _per_agent_vector(r, v, "eta0", where, n, w0.shape[0])
    if eta0 is None:
        return None
    return {
        "known_to": known_to,
        "leader": leader,
        "g": g,
        "eta0": eta0,
        "exo": Exosystem(phi=phi, gamma=gamma, w0=w0),
    }


def _read_exosystem(
    r: _Reader, doc: dict[str, Any], where: str, p: int, state: str
) -> tuple[Array, Array, Array, Array] | None:
    """(w0, Phi, Gamma, G) of an exosystem w' = Phi w, output Gamma w, with its internal
    model's gain G (default Gamma^T); None (problems recorded) if any is unusable."""
    w0 = r.value(doc, "w0", where, arrays.array, fix=f"give the exosystem's initial state {state}")
    if w0 is None or w0.ndim != 1:
        if w0 is not None:
            r.problem(f"{where}.w0", "must be a vector.")
        return None
    q = w0.shape[0]
    phi = r.value(doc, "Phi", where, lambda x: arrays.matrix(x, q, q), default=0.0)
    gamma = r.value(
        doc,
        "Gamma",
        where,
        lambda x: arrays.matrix(x, p, q),
        default=np.eye(p).tolist() if q == p else ...,
    )
    g = r.value(
        doc,
        "G",
        where,
        lambda x: arrays.matrix(x, q, p),
        default=gamma.T.tolist() if gamma is not None else 0.0,
    )
    if phi is None or gamma is None or g is None:
        return None
    return w0, phi, gamma, g


def _per_agent_vector(
    r: _Reader, doc: dict[str, Any], key: str, where: str, n: int, size: int
) -> dict[int, Array] | None:
    """A vector for every agent: one vector (or scalar) for all, or a list of N vectors."""
    raw = doc.get(key, 0.0)
    try:
        a = arrays.array(raw)
        if a.ndim == 2:
            if a.shape != (n, size):
                raise ValueError(f"expected {n} rows of {size} numbers")
            return {i: a[i - 1] for i in range(1, n + 1)}
        single = arrays.vector(raw, size)
        return {i: single.copy() for i in range(1, n + 1)}
    except ValueError as exc:
        r.problem(f"{where}.{key}", f"{exc}.")
        return None


def _per_agent_matrix(
    r: _Reader, doc: dict[str, Any], key: str, where: str, n: int, p: int, default: float
) -> tuple[Array, ...]:
    raw = doc.get(key, default)
    try:
        return tuple(arrays.matrix(raw, p, p) for _ in range(n))
    except ValueError as exc:
        r.problem(f"{where}.{key}", f"{exc}.", f"give a number (times I_{p}) or a {p}x{p} matrix")
        return tuple(np.eye(p) for _ in range(n))


_DISTURBANCE_KEYS = {"Phi", "Gamma", "w0", "G", "theta0"}


def _read_disturbances(r: _Reader, doc: Any, n: int, p: int) -> tuple[AgentDisturbance | None, ...]:
    if doc is None:
        return tuple(None for _ in range(n))
    base = r.section(doc, "disturbance", _DISTURBANCE_KEYS | {"per_agent"})
    overrides = _agent_overrides(r, base, "disturbance", n, _DISTURBANCE_KEYS)
    result: list[AgentDisturbance | None] = []
    for i in range(1, n + 1):
        merged = {**{k: v for k, v in base.items() if k != "per_agent"}, **overrides.get(i, {})}
        where = f"disturbance.per_agent.{i}" if i in overrides else "disturbance"
        exo = _read_exosystem(r, merged, where, p, "w^d_i(0)")
        theta0 = (
            r.value(merged, "theta0", where, partial(arrays.vector, size=exo[0].size), default=0.0)
            if exo
            else None
        )
        if exo is None or theta0 is None:
            result.append(None)
            continue
        w0, phi, gamma, g = exo
        result.append(AgentDisturbance(Exosystem(phi=phi, gamma=gamma, w0=w0), g, theta0))
    return tuple(result)


_EDGE_MODEL_KEYS = {"quantizer", "delta", "noise", "band", "dropout", "delay", "event_triggered"}
MAX_DELAY = 10_000  # steps a sample may spend in transit (the delay line holds them all)


def _probability(value: Any) -> float:
    number = arrays.scalar(value)
    if not 0.0 <= number < 1.0:
        raise ValueError(f"must be a probability from 0 up to (not including) 1, got {number}")
    return number


def _finite(convert: Callable[[Any], float]) -> Callable[[Any], float]:
    def checked(value: Any) -> float:
        number = convert(value)
        if not np.isfinite(number):
            raise ValueError(f"must be finite, got {number}")
        return number

    return checked


def _seed(value: Any) -> int:
    if type(value) is not int or not 0 <= value <= MAX_SEED:
        raise ValueError(f"must be a whole number from 0 to 2^63 - 1, got {value!r}")
    return value


def _read_sensing(r: _Reader, doc: Any, m: int) -> SensingConfig | None:
    """The ``sensing:`` section: a seed, a ``default`` model for every edge and
    ``per_edge: {k: model}`` (edge k gets exactly that model, not merged with the default)."""
    where = "sensing"
    top = r.section(doc, where, {"seed", "default", "per_edge"}, required=True)
    seed = r.value(top, "seed", where, _seed, default=0, fix="give a whole number, e.g. seed: 1")
    default = _read_edge_model(r, top.get("default"), f"{where}.default")
    raw = top.get("per_edge") or {}
    overrides: dict[int, EdgeModel | None] = {}
    if not isinstance(raw, dict):
        r.problem(
            f"{where}.per_edge",
            "must map edge numbers to models.",
            "e.g. per_edge: {3: {dropout: 0.1}}",
        )
        raw = {}
    for key, model in raw.items():
        if type(key) is not int or not 1 <= key <= m:
            r.problem(
                f"{where}.per_edge.{key}",
                f"names no edge (edges are 1..{m}, in graph order).",
                f"use edge numbers from 1 to {m}",
            )
            continue
        overrides[key] = _read_edge_model(r, model, f"{where}.per_edge.{key}")
    if seed is None or default is None or any(v is None for v in overrides.values()):
        return None
    edges = tuple(overrides.get(k) or default for k in range(1, m + 1))
    return SensingConfig(seed=seed, edges=edges)


def _read_edge_model(r: _Reader, doc: Any, where: str) -> EdgeModel | None:
    """One edge's model; None (problems recorded) if anything is wrong."""
    before = len(r.problems)
    if doc is None:
        return EdgeModel()
    spec = r.section(doc, where, _EDGE_MODEL_KEYS)
    if not isinstance(doc, dict):
        return None
    quantizer = r.value(
        spec,
        "quantizer",
        where,
        _choice(QUANTIZERS),
        default="sign",
        fix=f"use one of {', '.join(QUANTIZERS)}",
    )
    delta = 0.0
    if quantizer in ("hysteresis", "dead_zone"):
        delta = (
            r.value(
                spec,
                "delta",
                where,
                _finite(_positive),
                fix=f"give the {quantizer} threshold, e.g. delta: 0.01",
            )
            or 0.0
        )
    elif "delta" in spec:
        r.problem(
            f"{where}.delta",
            "applies only to quantizer hysteresis or dead_zone.",
            "remove it, or choose one of those quantizers",
        )
    noise = (
        r.value(
            spec,
            "noise",
            where,
            _finite(_non_negative),
            default=0.0,
            fix="give sigma >= 0 of the noise on z~ (z^ = z~ + sigma n), e.g. noise: 0.01",
        )
        or 0.0
    )
    band = 0.0
    choice: BandChoice | None = "random"
    band_doc = spec.get("band")
    if band_doc is not None:
        if quantizer != "sign":
            r.problem(
                f"{where}.band",
                f"applies only to quantizer sign ({quantizer} has its own threshold delta).",
                "remove it or use quantizer: sign",
            )
        else:
            bd = r.section(band_doc, f"{where}.band", {"epsilon", "choice"})
            band = (
                r.value(
                    bd,
                    "epsilon",
                    f"{where}.band",
                    _finite(_positive),
                    fix="e.g. band: {epsilon: 0.01}",
                )
                or 0.0
            )
            choice = r.value(
                bd,
                "choice",
                f"{where}.band",
                _choice(BAND_CHOICES),
                default="random",
                fix=f"use one of {', '.join(BAND_CHOICES)}",
            )
    dropout = (
        r.value(
            spec,
            "dropout",
            where,
            _probability,
            default=0.0,
            fix="give the probability of losing a sample, e.g. dropout: 0.1 (1 would lose all)",
        )
        or 0.0
    )
    delay = _read_delay(r, spec.get("delay"), f"{where}.delay")
    heartbeat = 0
    event = spec.get("event_triggered")
    if event is not None:
        ed = r.section(event, f"{where}.event_triggered", {"heartbeat"})
        heartbeat = (
            r.value(
                ed,
                "heartbeat",
                f"{where}.event_triggered",
                _whole(1),
                fix="send at least every N steps: event_triggered: {heartbeat: 100}",
            )
            or 0
        )
    if len(r.problems) > before or quantizer is None or choice is None or delay is None:
        return None
    return EdgeModel(
        quantizer=quantizer,
        delta=delta,
        noise=noise,
        band=band,
        band_choice=choice,
        dropout=dropout,
        delay=delay,
        heartbeat=heartbeat,
    )


def _read_delay(r: _Reader, doc: Any, where: str) -> tuple[int, int] | None:
    """``delay: d`` (steps) or ``delay: {min: a, max: b}`` (uniform in [a, b])."""
    steps = _whole(0, MAX_DELAY)
    fix = f"give whole steps 0..{MAX_DELAY}: delay: 3 or delay: {{min: 1, max: 4}}"
    if doc is None:
        return 0, 0
    if isinstance(doc, dict):
        spec = r.section(doc, where, {"min", "max"})
        lo = r.value(spec, "min", where, steps, fix=fix)
        hi = r.value(spec, "max", where, steps, fix=fix)
        if lo is None or hi is None:
            return None
        if lo > hi:
            r.problem(where, f"has min {lo} above max {hi}.", "make min <= max")
            return None
        return lo, hi
    try:
        d = steps(doc)
    except (ValueError, TypeError) as exc:
        r.problem(where, f"{exc}.", fix)
        return None
    return d, d


def load_scenario(path: str | Path) -> Scenario:
    """Read, parse and validate a scenario file; raises ScenarioError naming every problem."""
    path = Path(path)
    text, problems = read_text(path)
    if text is None:
        raise ScenarioError(str(path), problems)
    doc, problems = parse_yaml(text)
    if problems:
        raise ScenarioError(str(path), problems)
    return parse_scenario(doc, str(path))
