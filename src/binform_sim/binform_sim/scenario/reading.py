"""Reading a scenario: YAML in, a validated :class:`Scenario` out, or every problem at once.

Reading collects every structural problem (unknown keys, wrong types and shapes) with the
field it is in and how to fix it; :func:`binform_sim.scenario.validation.validate` then
checks what the paper's results need. Either step raises :class:`ScenarioError`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from binform_agent.rejection import VARIANTS, Variant
from binform_common.discretize import Array
from binform_common.stamps import MAX_STAMP_S, step_ns
from binform_sim.scenario import arrays
from binform_sim.scenario.dynamics_reading import (
    per_agent_matrix,
    read_disturbances,
    read_plants,
    read_velocity,
    rows,
)
from binform_sim.scenario.graph import Edge, edges_from_incidence, formation_from_offsets
from binform_sim.scenario.model import Problem, Scenario, ScenarioError
from binform_sim.scenario.numbers import MAX_AGENTS, steps_problem
from binform_sim.scenario.reader import (
    Reader,
    one_of,
    positive,
    whole,
)
from binform_sim.scenario.realtime import FIELDS as REALTIME_FIELDS
from binform_sim.scenario.realtime import RealtimeRates, read_rates, realtime_problems
from binform_sim.scenario.sensing_reading import read_sensing
from binform_sim.scenario.text import parse_yaml, read_text
from binform_sim.scenario.validation import validate

SECTIONS = {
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
}  # the top-level keys of a scenario file


def parse_scenario(doc: Any, source: str = "<scenario>") -> Scenario:
    """Build a :class:`Scenario` from a parsed YAML document and validate it."""
    r = Reader()
    if not isinstance(doc, dict) or not doc:
        raise ScenarioError(source, [_not_a_scenario(doc)])
    top = r.section(doc, "scenario", SECTIONS)
    name = str(top.get("name") or Path(source).stem)
    p, n = _read_size(r, top)
    if p is None or n is None:
        raise ScenarioError(source, r.problems)

    graph = r.section(top.get("graph"), "graph", {"edges", "incidence"}, required=True)
    before = len(r.problems)
    edges = _read_edges(r, graph, n)
    m = len(edges)
    # with an edge refused, z*'s rows cannot be matched to edges: its shape is not checked
    edges_read = len(r.problems) == before
    z_star = _read_formation(r, top.get("formation"), edges if edges_read else None, n, p)

    x0, xi0 = _read_initial(r, top.get("initial"), n, p)

    plants = read_plants(r, top.get("plant"), n)
    velocity = read_velocity(r, top.get("reference_velocity"), n, p)
    disturbances = read_disturbances(r, top.get("disturbance"), n, p)

    variant, gains, xi_hat0 = _read_controller(r, top.get("controller"), n, p)

    dt, duration = _read_time(r, top.get("time"))
    # an empty "sensing:" (null) is no section: the ideal sign, as without one
    sensing = read_sensing(r, top["sensing"], m) if top.get("sensing") is not None else None
    rates = _read_realtime(r, top.get("realtime"), dt, duration)
    require = _read_validation(r, top.get("validation"))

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
    _missing(r, read)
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


def _not_a_scenario(doc: Any) -> Problem:
    """What a document that is not a mapping of sections is told."""
    got = {type(None): "nothing", dict: "an empty mapping"}.get(
        type(doc), f"a {type(doc).__name__}"
    )
    return Problem(
        "scenario",
        f"is {'empty' if not doc else 'not a mapping'}: the file holds {got}, not sections.",
        "write its sections as top-level keys (dimension: 2, agents: 5, graph:, formation:, "
        "initial:, reference_velocity:, time:, ...), as config/paper/a_leader_only.yaml does",
    )


def _read_size(r: Reader, top: dict[str, Any]) -> tuple[int | None, int | None]:
    """p (``dimension``) and N (``agents``), read before anything per agent is built."""
    p = r.value(top, "dimension", "", whole(1, 3), fix="set dimension: 1, 2 or 3 (p)")
    n = r.value(
        top,
        "agents",
        "",
        whole(2, MAX_AGENTS),
        fix=f"set agents: N, the number of agents (2 <= N <= {MAX_AGENTS}; docs/performance.md "
        "has runs of up to 200)",
    )
    return p, n


def _read_validation(r: Reader, doc: Any) -> bool:
    """``validation.require_guarantee``: refuse a scenario no result of the paper covers
    (default true)."""
    checks = r.section(doc, "validation", {"require_guarantee"})
    require = checks.get("require_guarantee", True)
    if not isinstance(require, bool):
        r.problem("validation.require_guarantee", "must be true or false.")
    return bool(require)


def _read_initial(r: Reader, doc: Any, n: int, p: int) -> tuple[Array | None, Array | None]:
    """``initial:``: every agent's position x_i(0) and plant state xi_i(0)."""
    initial = r.section(doc, "initial", {"x", "xi"}, required=True)
    x0 = r.value(
        initial,
        "x",
        "initial",
        lambda v: arrays.matrix(v, n, p),
        fix=f"give one position per agent: {n} rows of {p}",
    )
    xi0 = r.value(initial, "xi", "initial", lambda v: rows(v, n, p), default=0.0)
    return x0, xi0


def _read_controller(
    r: Reader, doc: Any, n: int, p: int
) -> tuple[Variant | None, tuple[Array, ...], Array | None]:
    """``controller:``: the disturbance-rejection variant, the observer gains and the
    observer's initial state."""
    controller = r.section(doc, "controller", {"variant", "observer_gain", "xi_hat0"})
    variant = r.value(controller, "variant", "controller", one_of(VARIANTS), default="plain")
    gains = per_agent_matrix(r, controller, "observer_gain", "controller", n, p, default=50.0)
    xi_hat0 = r.value(controller, "xi_hat0", "controller", lambda v: rows(v, n, p), default=0.0)
    return variant, gains, xi_hat0


def _read_formation(r: Reader, doc: Any, edges: list[Edge] | None, n: int, p: int) -> Array | None:
    """``formation:``: z* per edge, or the positions x* it is taken from (edges None: the
    graph was refused, so z*'s numbers are read but not its shape)."""
    formation = r.section(doc, "formation", {"z_star", "positions"}, required=True)
    z_star = None
    if "z_star" in formation and "positions" in formation:
        r.problem("formation", "gives both z_star and positions.", "keep one of them")
    elif "positions" in formation:
        x_star = r.value(formation, "positions", "formation", lambda v: arrays.matrix(v, n, p))
        z_star = formation_from_offsets(edges, x_star) if x_star is not None and edges else None
    elif edges is None:
        r.value(formation, "z_star", "formation", arrays.array)
    else:
        m = len(edges)
        z_star = r.value(
            formation,
            "z_star",
            "formation",
            lambda v: arrays.matrix(v, m, p),
            fix=f"give one [{', '.join(['dx', 'dy', 'dz'][:p])}] per edge, "
            f"{m} in all, in edge order",
        )
    return z_star


def _read_time(r: Reader, doc: Any) -> tuple[float | None, float | None]:
    """``time:``: dt (a whole number of nanoseconds) and a duration of whole steps of it,
    from 1 to MAX_STEPS, its last stamp within what a stamp holds."""
    timing = r.section(doc, "time", {"dt", "duration"}, required=True)
    dt = r.value(timing, "dt", "time", positive, fix="set time.dt, e.g. 0.001 (seconds)")
    duration = r.value(
        timing, "duration", "time", positive, fix="set time.duration in seconds, e.g. 30"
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
            dt = None
    if duration is not None and duration > MAX_STAMP_S:
        r.problem(
            "time.duration",
            f"is {duration:g} s, more than a stamp holds ({MAX_STAMP_S} s, about 68 years).",
            "shorten the run",
        )
    elif dt is not None and duration is not None:
        problem = steps_problem(duration / dt, dt)
        if problem is not None:
            r.problem("time.duration", *problem)
    return dt, duration


def _missing(r: Reader, read: dict[str, Any]) -> None:
    """A value that came out empty without a problem of its own is missing."""
    if r.problems:
        return
    for field, value in read.items():
        if value is None:
            r.problem(
                field, "is missing or empty.", "give it as config/paper/a_leader_only.yaml does"
            )


def _read_realtime(
    r: Reader, doc: Any, dt: float | None, duration: float | None
) -> RealtimeRates | None:
    """The ``realtime:`` section (binform_sim.scenario.realtime), defaults filled in; checked
    here only if present (``binform run --mode realtime`` checks the defaults)."""
    section = r.section(doc, "realtime", set(REALTIME_FIELDS))
    if dt is None or duration is None or doc is None:
        return None
    rates, bad = read_rates(section, dt)
    for name, why in bad:
        example = "0.5" if name in ("real_time_factor", "command_timeout_s") else "100"
        r.problem(f"realtime.{name}", f"{why}.", f"set realtime.{name}, e.g. {example}")
    if rates is None:
        return None
    for where, message, fix in realtime_problems(rates, duration):
        r.problem(where, message, fix)
    return rates


def _read_edges(r: Reader, graph: dict[str, Any], n: int) -> list[Edge]:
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
    pairs: set[frozenset[int]] = set()  # the agent pairs joined so far (O(1) repeat check)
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
        elif frozenset(pair) in pairs:
            r.problem(
                where, f"repeats the edge between agents {head} and {tail}.", "list each pair once"
            )
        else:
            edges.append((head, tail))
            pairs.add(frozenset(pair))
    return edges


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
