"""The ``sensing:`` section of a scenario: a seed, a default model for every edge and
per-edge models (:mod:`binform_sensor.models`), each law's fields checked."""

from __future__ import annotations

from typing import Any

from binform_sensor.models import (
    BAND_CHOICES,
    MAX_SEED,
    QUANTIZERS,
    BandChoice,
    EdgeModel,
    Quantizer,
    SensingConfig,
)
from binform_sim.scenario.numbers import MAX_STEPS, shown
from binform_sim.scenario.reader import (
    Reader,
    non_negative,
    one_of,
    positive,
    probability,
    whole,
)

_EDGE_MODEL_KEYS = {"quantizer", "delta", "noise", "band", "dropout", "delay", "event_triggered"}
MAX_DELAY = 10_000  # steps a sample may spend in transit (the delay line holds them all)
MAX_HEARTBEAT = MAX_STEPS  # steps: a run has no more


def seed_value(value: Any) -> int:
    if type(value) is not int or not 0 <= value <= MAX_SEED:
        raise ValueError(f"must be a whole number from 0 to 2^63 - 1, got {shown(value)}")
    return value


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
    quantizer, delta = _quantizer(r, spec, where)
    noise = (
        r.value(
            spec,
            "noise",
            where,
            non_negative,
            default=0.0,
            fix="give sigma >= 0 of the noise on z~ (z^ = z~ + sigma n), e.g. noise: 0.01",
        )
        or 0.0
    )
    band, choice = _band(r, spec.get("band"), where, quantizer)
    dropout = (
        r.value(
            spec,
            "dropout",
            where,
            probability,
            default=0.0,
            fix="give the probability of losing a sample, e.g. dropout: 0.1 (1 would lose all)",
        )
        or 0.0
    )
    delay = read_delay(r, spec.get("delay"), f"{where}.delay")
    heartbeat = _heartbeat(r, spec.get("event_triggered"), where)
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


def _quantizer(r: Reader, spec: dict[str, Any], where: str) -> tuple[Quantizer | None, float]:
    """The quantizer and its threshold delta (hysteresis and dead zone only)."""
    quantizer = r.value(
        spec,
        "quantizer",
        where,
        one_of(QUANTIZERS),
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
                positive,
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
    return quantizer, delta


def _band(
    r: Reader, doc: Any, where: str, quantizer: str | None
) -> tuple[float, BandChoice | None]:
    """``band: {epsilon, choice}`` of the sign quantizer: its width and how a sign inside it
    is chosen (default: no band)."""
    if doc is None:
        return 0.0, "random"
    if quantizer != "sign":
        r.problem(
            f"{where}.band",
            f"applies only to quantizer sign ({quantizer} has its own threshold delta).",
            "remove it or use quantizer: sign",
        )
        return 0.0, "random"
    bd = r.section(doc, f"{where}.band", {"epsilon", "choice"})
    epsilon = (
        r.value(
            bd,
            "epsilon",
            f"{where}.band",
            positive,
            fix="e.g. band: {epsilon: 0.01}",
        )
        or 0.0
    )
    choice = r.value(
        bd,
        "choice",
        f"{where}.band",
        one_of(BAND_CHOICES),
        default="random",
        fix=f"use one of {', '.join(BAND_CHOICES)}",
    )
    return epsilon, choice


def _heartbeat(r: Reader, doc: Any, where: str) -> int:
    """``event_triggered: {heartbeat: N}``: at least one sample every N steps (0: periodic)."""
    if doc is None:
        return 0
    ed = r.section(doc, f"{where}.event_triggered", {"heartbeat"})
    return (
        r.value(
            ed,
            "heartbeat",
            f"{where}.event_triggered",
            whole(1, MAX_HEARTBEAT),
            fix="send at least every N steps: event_triggered: {heartbeat: 100}",
        )
        or 0
    )


def read_delay(r: Reader, doc: Any, where: str) -> tuple[int, int] | None:
    """``delay: d`` (steps) or ``delay: {min: a, max: b}`` (uniform in [a, b])."""
    steps = whole(0, MAX_DELAY)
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
