"""How a scenario is read: a walk over the YAML tree that converts values and records every
problem (field, what is wrong, the fix) instead of stopping at the first, and the value
converters the readers share."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from binform_sim.scenario.model import Problem
from binform_sim.scenario.numbers import NON_NEGATIVE, POSITIVE, PROBABILITY, Whole

T = TypeVar("T")
C = TypeVar("C", bound=str)


class Reader:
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


positive = POSITIVE  # the converters of numeric fields: binform_sim.scenario.numbers
non_negative = NON_NEGATIVE
probability = PROBABILITY


def whole(low: int, high: int) -> Whole:
    """A whole number from ``low`` to ``high``: every whole field has an upper bound."""
    return Whole(low, high)


def one_of(options: tuple[C, ...]) -> Callable[[Any], C]:
    def convert(value: Any) -> C:
        if value not in options:
            raise ValueError(f"must be one of {', '.join(options)}, got {value!r}")
        return options[options.index(value)]

    return convert
