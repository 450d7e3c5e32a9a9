"""The one dataclass <-> ROS parameters codec: every part round-trips and refuses by name."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pytest

from binform_common.codec import (
    BOOL,
    FLOAT,
    INT,
    Columns,
    IfPresent,
    List,
    Matrix,
    Numbered,
    Record,
    Scalar,
    Tagged,
    choice,
)
from binform_common.parameters import ParameterError
from binform_sensor import parameters as sensor_params
from binform_sensor.models import EdgeModel, SensingConfig
from binform_sim.scenario import load_scenario
from support import ROOT


@dataclass(frozen=True)
class Pair:
    lo: int
    hi: int


@dataclass(frozen=True)
class Edge:
    kind: str
    span: tuple[int, int]
    on: bool


@dataclass(frozen=True)
class Circle:
    r: float


@dataclass(frozen=True)
class Square:
    side: float


@dataclass(frozen=True)
class Thing:
    n: int
    m: np.ndarray
    shape: object
    edges: tuple[Edge, ...]
    pairs: tuple[Pair | None, ...]
    extra: Pair | None


CODEC = Record(
    Thing,
    {
        "n": ("count", INT),
        "m": ("m", Matrix()),
        "shape": (
            "shape",
            Tagged(
                "kind",
                {
                    "circle": (Circle, Record(Circle, {"r": ("radius", FLOAT)})),
                    "square": (Square, Record(Square, {"side": ("side", FLOAT)})),
                },
            ),
        ),
        "edges": (
            "edge",
            Columns(
                Edge,
                {
                    "kind": ("kind", choice(("a", "b"))),
                    "span": (("min", "max"), INT),
                    "on": ("on", BOOL),
                },
                empty=True,
            ),
        ),
        "pairs": (
            "",
            Numbered(
                "item_{}",
                IfPresent(Record(Pair, {"lo": ("lo", INT), "hi": ("hi", INT)}), "lo"),
                "count",
            ),
        ),
        "extra": ("extra", IfPresent(Record(Pair, {"lo": ("lo", INT), "hi": ("hi", INT)}), "lo")),
    },
)
THING = Thing(
    n=2,
    m=np.array([[1.0, 0.1], [1e-300, -3.0]]),
    shape=Square(0.7),
    edges=(Edge("a", (1, 2), True), Edge("b", (0, 0), False)),
    pairs=(None, Pair(3, 4)),
    extra=None,
)


def test_each_part_writes_its_parameters_and_reads_them_back() -> None:
    flat = CODEC.to_parameters(THING)
    assert flat == {
        "count": 2,
        "m": [1.0, 0.1, 1e-300, -3.0],
        "m_shape": [2, 2],
        "shape.kind": "square",
        "shape.side": 0.7,
        "edge.kind": ["a", "b"],
        "edge.min": [1, 0],
        "edge.max": [2, 0],
        "edge.on": [True, False],
        "item_2.lo": 3,
        "item_2.hi": 4,
    }
    back = CODEC.from_parameters(flat)
    assert np.array_equal(back.m, THING.m)
    assert replace(back, m=None) == replace(THING, m=None)
    empty = replace(THING, edges=(), extra=Pair(5, 6), shape=Circle(2.0))
    flat = CODEC.to_parameters(empty)
    assert not any(k.startswith("edge.") for k in flat) and flat["extra.lo"] == 5
    assert replace(CODEC.from_parameters(flat), m=None) == replace(empty, m=None)


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"count": "2"}, "'count' = '2': give a int"),
        ({"count": True}, "'count'"),
        ({"shape.kind": "hexagon"}, "shape.kind is 'hexagon'; expected one of circle, square"),
        ({"edge.kind": ["a", "c"]}, "'edge.kind\\[1\\]' = 'c': use one of a, b"),
        ({"edge.on": [True]}, "edge.kind 2, edge.span 2, edge.on 1"),
        ({"edge.max": [2]}, "edge.min 2, edge.max 1"),
        ({"m_shape": [3, 3]}, "'m' and its shape disagree"),
        ({"edge.on": "yes"}, "'edge.on' = 'yes': give a list"),
    ],
)
def test_a_wrong_parameter_is_refused_by_its_name(change: dict, named: str) -> None:
    with pytest.raises(ParameterError, match=named):
        CODEC.from_parameters({**CODEC.to_parameters(THING), **change})


def test_a_missing_parameter_is_refused_by_its_name() -> None:
    flat = CODEC.to_parameters(THING)
    for name in ("count", "m_shape", "shape.side", "item_2.hi"):
        with pytest.raises(ParameterError, match=f"parameter '{name}' is missing"):
            CODEC.from_parameters({k: v for k, v in flat.items() if k != name})


def test_scalars_take_ints_for_floats_defaults_and_checks() -> None:
    assert FLOAT.decode({"x": 3}, "x") == 3.0 and isinstance(FLOAT.decode({"x": 3}, "x"), float)
    assert Scalar(bool, default=False).decode({}, "flag") is False
    positive = Scalar(int, lambda v: None if v > 0 else "give N >= 1")
    with pytest.raises(ParameterError, match="'n' = 0: give N >= 1"):
        positive.decode({"n": 0}, "n")
    assert List(INT).decode({"k": [1, 2]}, "k") == (1, 2)


def test_the_sensor_refuses_a_model_the_scenario_would_refuse() -> None:
    """The sensing rules are checked once (binform_sensor.rules): the
    sensor node's parameters go through the rules the scenario's section is read by."""
    s = load_scenario(ROOT / "config" / "sensing" / "mixed.yaml")
    assert s.sensing is not None
    good = sensor_params.to_parameters(s.sensor_config())
    assert sensor_params.from_parameters(good).sensing == s.sensing
    for edges, words in (
        ((EdgeModel(dropout=1.5),) * s.m, "edge 1's dropout must be a probability"),
        ((EdgeModel(delay=(4, 2)),) * s.m, "edge 1's delay has min 4 above max 2"),
        ((EdgeModel(quantizer="hysteresis"),) * s.m, "edge 1's delta must be positive"),
        ((EdgeModel(band=0.1, quantizer="dead_zone", delta=0.1),) * s.m, "applies only"),
    ):
        bad = replace(s.sensor_config(), sensing=SensingConfig(seed=1, edges=edges))
        with pytest.raises(ParameterError, match=words):
            sensor_params.from_parameters(sensor_params.to_parameters(bad))
    short = {**good, "sensing.heartbeat": good["sensing.heartbeat"][:-1]}
    with pytest.raises(ParameterError, match="differ in length"):
        sensor_params.from_parameters(short)
