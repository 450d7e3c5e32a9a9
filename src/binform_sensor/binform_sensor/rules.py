"""The rules a sensing model must keep, written once: each field's domain (:data:`FIELD_RULES`,
with the fix a user is told) and the rules between fields (:func:`edge_model_problems`).
The scenario's ``sensing:`` section is read by them (binform_sim.scenario.sensing_reading
refuses a field as it reads it, then the whole model) and the sensor node's parameters are
checked by them (binform_sensor.parameters), so the two cannot disagree."""

from __future__ import annotations

import math
from collections.abc import Callable

from binform_sensor.models import BAND_CHOICES, MAX_SEED, QUANTIZERS, EdgeModel, SensingConfig

MAX_DELAY = 10_000  # steps a sample may spend in transit (the delay line holds them all)
Rule = Callable[[float], "str | None"]  # why a value is refused, or None


def _positive(v: float) -> str | None:
    return None if math.isfinite(v) and v > 0 else f"must be positive and finite, got {v}"


def _not_negative(v: float) -> str | None:
    return None if math.isfinite(v) and v >= 0 else f"must be finite and not negative, got {v}"


def _probability(v: float) -> str | None:
    ok = 0.0 <= v < 1.0
    return None if ok else f"must be a probability from 0 up to (not including) 1, got {v}"


def _steps(v: float) -> str | None:
    ok = v == int(v) and 0 <= v <= MAX_DELAY
    return None if ok else f"must be a whole number from 0 to {MAX_DELAY}, got {v}"


def _heartbeat(v: float) -> str | None:
    return None if v == int(v) and v >= 1 else f"must be a whole number at least 1, got {v}"


# field -> (its rule, the fix); "delta" where the quantizer has a threshold, "band.epsilon"
# where there is a band, "event_triggered.heartbeat" where the edge is event-triggered
FIELD_RULES: dict[str, tuple[Rule, str]] = {
    "delta": (_positive, "give the quantizer's threshold, e.g. delta: 0.01"),
    "noise": (
        _not_negative,
        "give sigma >= 0 of the noise on z~ (z^ = z~ + sigma n), e.g. noise: 0.01",
    ),
    "band.epsilon": (_positive, "e.g. band: {epsilon: 0.01}"),
    "dropout": (
        _probability,
        "give the probability of losing a sample, e.g. dropout: 0.1 (1 would lose all)",
    ),
    "delay": (_steps, f"give whole steps 0..{MAX_DELAY}: delay: 3 or delay: {{min: 1, max: 4}}"),
    "event_triggered.heartbeat": (
        _heartbeat,
        "send at least every N steps: event_triggered: {heartbeat: 100}",
    ),
}


def field_problem(name: str, value: float) -> tuple[str, str, str] | None:
    """(field, what is wrong, the fix) if ``value`` breaks the rule of field ``name``."""
    rule, fix = FIELD_RULES[name]
    why = rule(value)
    return None if why is None else (name, f"{why}.", fix)


def edge_model_problems(m: EdgeModel) -> list[tuple[str, str, str]]:
    """Why an edge's model cannot run, as (field, what is wrong, the fix) for every rule it
    breaks: its options, each field's rule (:data:`FIELD_RULES`) and the rules between
    fields."""
    out: list[tuple[str, str, str]] = []
    if m.quantizer not in QUANTIZERS:
        out.append(("quantizer", f"is {m.quantizer!r}.", f"use one of {', '.join(QUANTIZERS)}"))
    if m.band_choice not in BAND_CHOICES:
        fix = f"use one of {', '.join(BAND_CHOICES)}"
        out.append(("band.choice", f"is {m.band_choice!r}.", fix))
    checked = [("noise", m.noise), ("dropout", m.dropout), *(("delay", d) for d in m.delay)]
    if m.quantizer in ("hysteresis", "dead_zone"):
        checked.append(("delta", m.delta))
    elif m.delta != 0:
        fix = "remove it, or choose one of those quantizers"
        out.append(("delta", "applies only to quantizer hysteresis or dead_zone.", fix))
    if m.band != 0:
        checked.append(("band.epsilon", m.band))
        if m.quantizer != "sign":
            why = f"applies only to quantizer sign ({m.quantizer} has its own threshold delta)."
            out.append(("band", why, "remove it or use quantizer: sign"))
    if m.heartbeat != 0:
        checked.append(("event_triggered.heartbeat", m.heartbeat))
    out += [p for name, value in checked if (p := field_problem(name, value)) is not None]
    if m.delay[0] > m.delay[1]:
        out.append(("delay", f"has min {m.delay[0]} above max {m.delay[1]}.", "make min <= max"))
    return list(dict.fromkeys(out))  # each once (a delay's two ends may break alike)


def sensing_problem(config: SensingConfig) -> str | None:
    """Why a sensing configuration cannot run (its seed, the first broken rule of an edge's
    model: :func:`edge_model_problems`), or None."""
    if not 0 <= config.seed <= MAX_SEED:
        return f"seed {config.seed} is outside 0..2^63 - 1"
    for k, model in enumerate(config.edges, start=1):
        for name, what, fix in edge_model_problems(model):
            return f"edge {k}'s {name} {what} Fix: {fix}"
    return None
