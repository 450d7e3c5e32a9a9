"""What a sweep has done so far, in ``OUT/sweep.json``, rewritten as rows arrive: the grid and
the options it runs with, and each finished point's row. ``binform sweep --resume`` reads it
back, refuses a different grid or different options (each difference named) and runs only
the points without an ``ok`` row.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from binform_common import files

STATE_FILE = "sweep.json"
VERSION = 1


class StateError(ValueError):
    """sweep.json cannot be resumed from; the message names the file and the fix."""


def scenario_digest(doc: Any) -> str:
    """The base scenario's content (as read, comments and layout aside)."""
    text = json.dumps(doc, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def spec(
    scenario: str,
    doc: Any,
    axes: list[tuple[str, list[Any]]],
    engine: str,
    options: dict[str, Any],
) -> dict[str, Any]:
    """What makes two sweeps the same sweep: the base scenario's content, the axes with
    their values in order, the engine and the options that change a point's result."""
    return {
        "scenario": scenario,
        "scenario_sha256": scenario_digest(doc),
        "axes": [[path, list(values)] for path, values in axes],
        "engine": engine,
        "options": options,
    }


def _values(values: list[Any]) -> str:
    return ",".join(json.dumps(v, default=str) for v in values)


def differences(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """How the sweep ``new`` differs from the one that wrote ``old`` (empty: the same)."""
    found = []
    if old.get("scenario_sha256") != new["scenario_sha256"]:
        found.append(
            f"the scenario differs: it ran {old.get('scenario')} with other content than "
            f"{new['scenario']} has now"
        )
    old_axes = {path: values for path, values in old.get("axes", [])}
    new_axes = {path: values for path, values in new["axes"]}
    for path in [*old_axes, *(p for p in new_axes if p not in old_axes)]:
        was, now = old_axes.get(path), new_axes.get(path)
        if was == now:
            continue
        said_was = "did not sweep it" if was is None else f"ran {_values(was)}"
        said_now = "does not sweep it" if now is None else f"gives {_values(now)}"
        found.append(f"{path}: the sweep {said_was}; this command {said_now}")
    if [p for p, _ in old.get("axes", [])] != [p for p, _ in new["axes"]] and not found:
        found.append("the --set options come in another order (the points would be others)")
    if old.get("engine") != new["engine"]:
        found.append(
            f"--engine: the sweep ran {old.get('engine')}; this command gives {new['engine']}"
        )
    old_options, new_options = old.get("options", {}), new["options"]
    for key in sorted(set(old_options) | set(new_options)):
        if old_options.get(key) != new_options.get(key):
            found.append(
                f"--{key}: the sweep ran {old_options.get(key)}; this command gives "
                f"{new_options.get(key)}"
            )
    return found


def write(out: Path, sweep: dict[str, Any], rows: dict[str, dict[str, Any]]) -> None:
    """sweep.json, replaced whole (a crash leaves the old one or the new one)."""
    text = json.dumps({"version": VERSION, "sweep": sweep, "rows": rows}, indent=1, default=str)
    files.write_text(out / STATE_FILE, text)


def read(out: Path) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """The sweep and its rows by point name from ``out/sweep.json``."""
    path = out / STATE_FILE
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise StateError(
            f"{out} holds no sweep to resume ({STATE_FILE} is missing); run without --resume"
        ) from None
    except (OSError, json.JSONDecodeError) as exc:
        raise StateError(
            f"cannot read {path}: {exc}; run the sweep again without --resume (--overwrite)"
        ) from exc
    if not isinstance(data, dict) or data.get("version") != VERSION:
        raise StateError(f"{path} is not a sweep state of this binform (version {VERSION})")
    return data["sweep"], data["rows"]
