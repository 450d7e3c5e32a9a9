"""The ``sensing:`` section of a scenario: a seed, a default model for every edge and
per-edge models (:mod:`binform_sensor.models`). Each field is read by the rule the sensor
node checks its parameters by too (:data:`binform_sensor.rules.FIELD_RULES`), then each
model by the rules between its fields (:func:`binform_sensor.rules.edge_model_problems`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from binform_sensor.models import (
    BAND_CHOICES,
    MAX_SEED,
    QUANTIZERS,
    BandChoice,
    EdgeModel,
    SensingConfig,
)
from binform_sensor.rules import FIELD_RULES, edge_model_problems
from binform_sim.scenario.arrays import scalar
from binform_sim.scenario.numbers import MAX_STEPS, shown
from binform_sim.scenario.reader import Reader, one_of, whole

_EDGE_MODEL_KEYS = {"quantizer", "delta", "noise", "band", "dropout", "delay", "event_triggered"}


def seed_value(value: Any) -> int:
    if type(value) is not int or not 0 <= value <= MAX_SEED:
        raise ValueError(f"must be a whole number from 0 to 2^63 - 1, got {shown(value)}")
    return value


def ruled(name: str, steps: bool = False) -> Callable[[Any], Any]:
    """A YAML value of field ``name`` (a number, or whole ``steps``) held to its rule."""
    rule = FIELD_RULES[name][0]

    def convert(value: Any) -> Any:
        number = whole(0, MAX_STEPS)(value) if steps else scalar(value)
        why = rule(number)
        if why is not None:
            raise ValueError(why)
        return number

    return convert


def _field(r: Reader, spec: dict[str, Any], key: str, where: str, name: str, **kw: Any) -> Any:
    """Field ``key`` of ``spec`` by the rule (and with the fix) of model field ``name``."""
    return r.value(spec, key, where, ruled(name, **kw), fix=FIELD_RULES[name][1])


def read_sensing(r: Reader, doc: Any, m: int) -> SensingConfig | None:
    """The ``sensing:`` section: a seed, a ``default`` model for every edge and
    ``per_edge: {k: model}`` (edge k gets exactly that model, not merged with the default)."""
    where = "sensing"
    top = r.section(doc, where, {"seed", "default", "per_edge"}, required=True)
    seed = r.value(
        top, "seed", where, seed_value, default=0, fix="give a whole number, e.g. seed: 1"
    )
    default = read_edge_model(r, top.get("default"), f"{where}.default")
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
                f"{where}.per_edge.{shown(key) if isinstance(key, int) else key}",
                f"names no edge (edges are 1..{m}, in graph order).",
                f"use edge numbers from 1 to {m}",
            )
            continue
        overrides[key] = read_edge_model(r, model, f"{where}.per_edge.{key}")
    if seed is None or default is None or any(v is None for v in overrides.values()):
        return None
    edges = tuple(overrides.get(k) or default for k in range(1, m + 1))
    return SensingConfig(seed=seed, edges=edges)


def read_edge_model(r: Reader, doc: Any, where: str) -> EdgeModel | None:
    """One edge's model; None (problems recorded) if anything is wrong."""
    before = len(r.problems)
    if doc is None:
        return EdgeModel()
    spec = r.section(doc, where, _EDGE_MODEL_KEYS)
    if not isinstance(doc, dict):
        return None
    quantizer = r.value(
        spec, "quantizer", where, one_of(QUANTIZERS), default="sign",
        fix=f"use one of {', '.join(QUANTIZERS)}",
    )  # fmt: skip
    thresholded = quantizer in ("hysteresis", "dead_zone")
    if thresholded and "delta" not in spec:
        r.problem(f"{where}.delta", "is missing.", f"give the {quantizer} threshold: delta: 0.01")
    delta = _field(r, spec, "delta", where, "delta") if "delta" in spec else 0.0
    noise = _field(r, spec, "noise", where, "noise") if "noise" in spec else 0.0
    band, choice = _band(r, spec.get("band"), where)
    dropout = _field(r, spec, "dropout", where, "dropout") if "dropout" in spec else 0.0
    delay = read_delay(r, spec.get("delay"), f"{where}.delay")
    heartbeat = _heartbeat(r, spec.get("event_triggered"), where)
    if len(r.problems) > before or quantizer is None or choice is None or delay is None:
        return None
    model = EdgeModel(
        quantizer=quantizer,
        delta=delta,
        noise=noise,
        band=band,
        band_choice=choice,
        dropout=dropout,
        delay=delay,
        heartbeat=heartbeat,
    )
    for name, what, fix in edge_model_problems(model):
        r.problem(f"{where}.{name}", what, fix)
    return None if len(r.problems) > before else model


def _band(r: Reader, doc: Any, where: str) -> tuple[float, BandChoice | None]:
    """``band: {epsilon, choice}`` of the sign quantizer: its width and how a sign inside it
    is chosen (default: no band)."""
    if doc is None:
        return 0.0, "random"
    bd = r.section(doc, f"{where}.band", {"epsilon", "choice"})
    epsilon = _field(r, bd, "epsilon", f"{where}.band", "band.epsilon") or 0.0
    choice = r.value(
        bd, "choice", f"{where}.band", one_of(BAND_CHOICES), default="random",
        fix=f"use one of {', '.join(BAND_CHOICES)}",
    )  # fmt: skip
    return epsilon, choice


def _heartbeat(r: Reader, doc: Any, where: str) -> int:
    """``event_triggered: {heartbeat: N}``: at least one sample every N steps (0: periodic)."""
    if doc is None:
        return 0
    ed = r.section(doc, f"{where}.event_triggered", {"heartbeat"})
    name = "event_triggered.heartbeat"
    return _field(r, ed, "heartbeat", f"{where}.event_triggered", name, steps=True) or 0


def read_delay(r: Reader, doc: Any, where: str) -> tuple[int, int] | None:
    """``delay: d`` (steps) or ``delay: {min: a, max: b}`` (uniform in [a, b]; min <= max is
    a rule of the model: edge_model_problems)."""
    if doc is None:
        return 0, 0
    if isinstance(doc, dict):
        spec = r.section(doc, where, {"min", "max"})
        lo = _field(r, spec, "min", where, "delay", steps=True)
        hi = _field(r, spec, "max", where, "delay", steps=True)
        return None if lo is None or hi is None else (lo, hi)
    try:
        d = ruled("delay", steps=True)(doc)
    except (ValueError, TypeError) as exc:
        r.problem(where, f"{exc}.", FIELD_RULES["delay"][1])
        return None
    return d, d
