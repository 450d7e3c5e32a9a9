"""Every number of a scenario, replaced: the scenarios and the walk that issue 33's fuzz
(benchmarks/numeric_fuzz.py) and its property test (tests/unit/test_numeric_extremes.py)
share. ROS-free."""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any

import yaml

_NUMERIC_TEXT = re.compile(r"^[-+0-9.eE sqrtpi()*/]+$")  # an arithmetic string: "-2 - sqrt(3)"


def cubic_scenario(paper: Path) -> dict[str, Any]:
    """Paper run A (from the folder ``paper``) with a cubic plant (per-agent entries), every
    sensing field and every realtime field set."""
    doc: dict[str, Any] = yaml.safe_load((paper / "a_leader_only.yaml").read_text())
    doc["name"] = "cubic_sensing_realtime"
    doc["plant"] = {
        "model": "cubic",
        "a": 1.0,
        "b": 2.0,
        "c": 0.5,
        "per_agent": {2: {"a": 2.0, "c": 1.0}, 4: {"b": 1.5}},
    }
    doc["sensing"] = {
        "seed": 3,
        "default": {
            "quantizer": "sign",
            "noise": 0.005,
            "band": {"epsilon": 0.01, "choice": "random"},
            "dropout": 0.1,
            "delay": {"min": 1, "max": 3},
            "event_triggered": {"heartbeat": 50},
        },
        "per_edge": {2: {"quantizer": "hysteresis", "delta": 0.01, "delay": 2}},
    }
    doc["realtime"] = {
        "plant_rate_hz": 1000,
        "odom_rate_hz": 100,
        "sensor_rate_hz": 100,
        "control_rate_hz": 100,
        "real_time_factor": 0.5,
        "command_timeout_s": 0.5,
    }
    return doc


def fuzzed_scenarios(paper: Path) -> dict[str, dict[str, Any]]:
    """The three scenarios whose numbers the fuzz replaces: paper runs A and D, the cubic one."""
    return {
        "A": yaml.safe_load((paper / "a_leader_only.yaml").read_text()),
        "D": yaml.safe_load((paper / "d_sec5_observer.yaml").read_text()),
        "cubic": cubic_scenario(paper),
    }


def numeric_leaves(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """The path of every number in ``doc``: ints, floats and arithmetic strings (not bools,
    not the name or description)."""
    if isinstance(doc, dict):
        return [
            path
            for key, value in doc.items()
            if key not in ("name", "description")
            for path in numeric_leaves(value, (*prefix, key))
        ]
    if isinstance(doc, list):
        return [path for i, v in enumerate(doc) for path in numeric_leaves(v, (*prefix, i))]
    if isinstance(doc, bool):
        return []
    if isinstance(doc, (int, float)) or (isinstance(doc, str) and _NUMERIC_TEXT.match(doc)):
        return [prefix]
    return []


def replaced(doc: Any, path: tuple[Any, ...], value: Any) -> Any:
    """A copy of ``doc`` with the leaf at ``path`` replaced by ``value``."""
    out = copy.deepcopy(doc)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out
