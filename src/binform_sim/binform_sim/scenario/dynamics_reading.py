"""The sections of a scenario that give the agents' dynamics: ``plant:``,
``reference_velocity:`` (the exosystem of v* and who knows it) and ``disturbance:`` (each
agent's matched disturbance), with their ``per_agent:`` overrides."""

from __future__ import annotations

from functools import partial
from typing import Any

import numpy as np

from binform_common.discretize import Array
from binform_common.exosystem import Exosystem
from binform_common.plant_model import PLANT_FAMILIES, PlantModel
from binform_sim.scenario import arrays
from binform_sim.scenario.model import AgentDisturbance
from binform_sim.scenario.numbers import shown
from binform_sim.scenario.reader import (
    Reader,
    non_negative,
    one_of,
    positive,
    whole,
)


def rows(value: Any, n: int, p: int) -> Array:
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


def agent_overrides(
    r: Reader, doc: dict[str, Any], where: str, n: int, allowed: set[str]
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
                f"{where}.per_agent.{shown(key) if isinstance(key, int) else key}",
                f"names no agent (agents are 1..{n}).",
                f"use agent numbers from 1 to {n}",
            )
            continue
        result[key] = r.section(override, f"{where}.per_agent.{key}", allowed)
    return result


_PLANT_KEYS = {"model", "a", "b", "c"}


def read_plants(r: Reader, doc: Any, n: int) -> tuple[PlantModel, ...]:
    base = r.section(doc, "plant", _PLANT_KEYS | {"per_agent"})
    overrides = agent_overrides(r, base, "plant", n, _PLANT_KEYS)
    plants = []
    for i in range(1, n + 1):
        merged = {**{k: v for k, v in base.items() if k != "per_agent"}, **overrides.get(i, {})}
        where = f"plant.per_agent.{i}" if i in overrides else "plant"
        family = r.value(merged, "model", where, one_of(PLANT_FAMILIES), default="linear")
        a = r.value(merged, "a", where, positive, default=1.0)
        b = r.value(merged, "b", where, positive, default=1.0)
        c = r.value(merged, "c", where, non_negative, default=0.0)
        plants.append(PlantModel(family=family or "linear", a=a or 1.0, b=b or 1.0, c=c or 0.0))
    return tuple(plants)


def read_velocity(r: Reader, doc: Any, n: int, p: int) -> dict[str, Any] | None:
    where = "reference_velocity"
    v = r.section(
        doc, where, {"known_to", "leader", "Phi", "Gamma", "w0", "G", "eta0"}, required=True
    )
    if not v:
        return None
    known_to = r.value(v, "known_to", where, one_of(("leader", "all")), default="leader")
    leader = None
    if known_to == "leader":
        leader = r.value(
            v, "leader", where, whole(1, n), fix="name the agent that knows v*, e.g. leader: 1"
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
    r: Reader, doc: dict[str, Any], where: str, p: int, state: str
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
    r: Reader, doc: dict[str, Any], key: str, where: str, n: int, size: int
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


def per_agent_matrix(
    r: Reader, doc: dict[str, Any], key: str, where: str, n: int, p: int, default: float
) -> tuple[Array, ...]:
    raw = doc.get(key, default)
    try:
        return tuple(arrays.matrix(raw, p, p) for _ in range(n))
    except ValueError as exc:
        r.problem(f"{where}.{key}", f"{exc}.", f"give a number (times I_{p}) or a {p}x{p} matrix")
        return tuple(np.eye(p) for _ in range(n))


_DISTURBANCE_KEYS = {"Phi", "Gamma", "w0", "G", "theta0"}


def read_disturbances(r: Reader, doc: Any, n: int, p: int) -> tuple[AgentDisturbance | None, ...]:
    if doc is None:
        return tuple(None for _ in range(n))
    base = r.section(doc, "disturbance", _DISTURBANCE_KEYS | {"per_agent"})
    overrides = agent_overrides(r, base, "disturbance", n, _DISTURBANCE_KEYS)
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
