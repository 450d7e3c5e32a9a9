"""A scenario file with some of its fields changed: ``binform run/reference --set PATH=VALUE``
and ``LaunchDescription.from_scenario(..., set={PATH: VALUE})``.

Paths and values are those of ``binform sweep --set`` (binform_sim.scenario.fields), one value
per field. A path must name a field the file holds, or one the scenario reader accepts there
(an optional section such as ``disturbance``); the changed document is then read as any
scenario file is, so a bad value is refused with the reader's message. What the run records
(``scenario.yaml``, the bag's /binform/scenario) is the changed document, headed by a comment
naming the file and the changes.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from binform_sim.scenario.fields import (
    Axis,
    FieldPathError,
    conflicts,
    has_field,
    parse_axis,
    parse_path,
    with_field,
)
from binform_sim.scenario.model import Problem, Scenario, ScenarioError
from binform_sim.scenario.reading import load_scenario, parse_scenario
from binform_sim.scenario.text import parse_yaml, read_text

UNKNOWN_FIELD = "is not a known field."


def _relates(field: str, path: str) -> bool:
    """True if a reader problem at ``field`` is about ``path`` or a section above it."""
    field = field.removeprefix("scenario.")
    return path == field or path.startswith((f"{field}.", f"{field}["))


def axis_problems(base: Any, axes: Sequence[Axis], source: str) -> list[Problem]:
    """Why each axis cannot address the scenario document ``base`` (empty: every axis can).
    A field the document does not hold yet is tried with the axis's first value and the
    reader asked whether it knows the field there."""
    problems = []
    for axis in axes:
        if has_field(base, axis.tokens):
            continue
        where = f"--set {axis.option!r}"
        try:
            doc = with_field(base, axis.tokens, axis.values[0])
        except FieldPathError as exc:
            problems.append(Problem(where, f"{exc}.", "give a path the scenario holds"))
            continue
        try:
            parse_scenario(doc, source)
        except ScenarioError as exc:
            unknown = [
                p
                for p in exc.problems
                if p.message == UNKNOWN_FIELD and _relates(p.field, axis.path)
            ]
            problems += [
                Problem(
                    where,
                    f"{axis.path} is not a field the scenario can hold ({p.field} "
                    f"{p.message[:-1]}).",
                    p.fix or "check the spelling",
                )
                for p in unknown[:1]
            ]
    return problems


def changes(sets: Sequence[str] | Mapping[str, Any]) -> list[str]:
    """``--set`` options as given, or ``{path: value}`` (a launch script's) as such options
    (each value as JSON, which YAML reads back as the same value)."""
    if isinstance(sets, Mapping):
        return [f"{path}={json.dumps(value)}" for path, value in sets.items()]
    return list(sets)


def _axes(sets: Sequence[str] | Mapping[str, Any]) -> tuple[list[Axis], list[Problem]]:
    """Each change as a one-value axis, and a Problem for each that cannot be one."""
    axes, refused = [], []
    items: list[str | tuple[str, Any]] = [*(sets.items() if isinstance(sets, Mapping) else sets)]
    for option, item in zip(changes(sets), items):
        try:
            if isinstance(item, tuple):  # (path, value) of a mapping: the value as given
                axis = Axis(item[0].strip(), parse_path(item[0]), (item[1],), option)
            else:
                axis = parse_axis(item)
        except FieldPathError as exc:
            refused.append(Problem(f"--set {option!r}", f"{exc}."))
            continue
        if len(axis.values) != 1:
            refused.append(
                Problem(
                    f"--set {option!r}",
                    f"gives {len(axis.values)} values; a run takes one per field.",
                    "give one value, or run them all with binform sweep --set",
                )
            )
            continue
        axes.append(axis)
    return axes, refused


def load_changed(path: str | Path, sets: Sequence[str] | Mapping[str, Any]) -> tuple[Scenario, str]:
    """The scenario of file ``path`` with each change applied, and the text the run records
    (the file's own text when there is no change). ScenarioError naming every problem: the
    file's, a change that does not parse, names no field or gives several values, and then
    the changed document's."""
    options, source = changes(sets), str(path)
    if not options:
        return load_scenario(path), Path(path).read_text()
    text, problems = read_text(Path(path))
    if text is None:
        raise ScenarioError(source, problems)
    doc, problems = parse_yaml(text)
    if problems:
        raise ScenarioError(source, problems)
    axes, refused = _axes(sets)
    refused += [Problem("--set", f"{why}.") for why in conflicts(axes)]
    refused += axis_problems(doc, axes, source)
    if refused:
        raise ScenarioError(source, refused)
    try:
        for axis in axes:
            doc = with_field(doc, axis.tokens, axis.values[0])
    except FieldPathError as exc:  # (conflicts() finds every case known; never a traceback)
        raise ScenarioError(source, [Problem(f"--set {axis.option!r}", f"{exc}.")]) from None
    said = f"{source} with --set {' '.join(options)}"
    return parse_scenario(doc, said), f"# {said}\n" + yaml.safe_dump(doc, sort_keys=False)
