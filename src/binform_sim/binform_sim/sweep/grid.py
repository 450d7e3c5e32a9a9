"""The grid of a sweep: ``--set`` axes, and one point per cell.

Each axis is checked against the scenario as ``binform run --set`` checks a field
(:func:`binform_sim.scenario.overrides.axis_problems`): a field the scenario holds, or one the
reader accepts there. Values that are not valid for the field are not refused here: their
points run, fail, and are reported in the table with the reader's message.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from typing import Any

from binform_sim.scenario.fields import (
    Axis,
    FieldPathError,
    conflicts,
    parse_axis,
    path_text,
    with_field,
)

MAX_POINTS = 10_000


class SweepInputError(ValueError):
    """A --set that cannot make a sweep; the message names the --set and the fix."""


@dataclass(frozen=True)
class Point:
    """One cell of the grid: its values per axis path, its document (None if the values
    cannot be set together: ``error`` says why) and the name of its run directory."""

    index: int
    values: tuple[tuple[str, Any], ...]
    doc: Any
    name: str
    error: str | None = None


def parse_axes(options: list[str]) -> list[Axis]:
    """Every ``--set`` parsed; SweepInputError naming each one that does not parse."""
    axes, problems, seen = [], [], set()
    for option in options:
        try:
            axis = parse_axis(option)
        except FieldPathError as exc:
            problems.append(f"--set {option!r}: {exc}")
            continue
        canonical = path_text(axis.tokens)
        if canonical in seen:
            problems.append(
                f"--set {option!r}: {canonical} is swept twice; give all its values in one --set"
            )
        seen.add(canonical)
        axes.append(axis)
    problems += conflicts(axes, same=False)  # a field swept twice: said above
    if not options:
        problems.append("no --set given; sweep at least one field, e.g. --set time.dt=0.004,0.002")
    if problems:
        raise SweepInputError("\n".join(problems))
    return axes


def _slug(value: Any) -> str:
    text = re.sub(r"[^A-Za-z0-9._=+-]+", "_", str(value)).strip("_")
    return text[:40] or "_"


def point_name(index: int, values: tuple[tuple[str, Any], ...]) -> str:
    """``003_time.dt=0.002``: index first (so directories sort in grid order), then the
    values of the fields that vary."""
    return f"{index:03d}_" + "_".join(f"{_slug(path)}={_slug(v)}" for path, v in values)


def grid_points(base: Any, axes: list[Axis]) -> list[Point]:
    """Every combination of the axes' values (the last axis varying fastest)."""
    count = 1
    for axis in axes:
        count *= len(axis.values)
    if count > MAX_POINTS:
        raise SweepInputError(
            f"the grid has {count} points, more than {MAX_POINTS}; sweep fewer values"
        )
    named = [n for n, axis in enumerate(axes) if len(axis.values) > 1] or list(range(len(axes)))
    points = []
    for index, combo in enumerate(itertools.product(*(axis.values for axis in axes))):
        values = tuple((axis.path, value) for axis, value in zip(axes, combo))
        doc, error = base, None
        try:
            for axis, value in zip(axes, combo):
                doc = with_field(doc, axis.tokens, value)
        except FieldPathError as exc:
            doc, error = None, str(exc)
        name = point_name(index, tuple(values[n] for n in named))
        points.append(Point(index, values, doc, name, error))
    return points
