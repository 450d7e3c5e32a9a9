"""Scenario field paths and ``--set`` values (binform_sim.scenario.fields) and the sweep grid
checked against a real scenario (binform_sim.sweep.grid)."""

from __future__ import annotations

import copy

import pytest
import yaml

from binform_sim.scenario import parse_scenario
from binform_sim.scenario.fields import (
    FieldPathError,
    get_field,
    has_field,
    parse_axis,
    parse_path,
    parse_value,
    path_text,
    split_values,
    with_field,
)
from binform_sim.scenario.overrides import axis_problems
from binform_sim.sweep.grid import SweepInputError, grid_points, parse_axes
from support import PAPER


@pytest.fixture(scope="module")
def run_a() -> dict:
    return yaml.safe_load((PAPER / "a_leader_only.yaml").read_text())


@pytest.mark.parametrize(
    ("text", "tokens"),
    [
        ("time.dt", ("time", "dt")),
        ("initial.x[2][0]", ("initial", "x", 2, 0)),
        ("initial.x.2.0", ("initial", "x", "2", "0")),
        ("plant.per_agent.2.a", ("plant", "per_agent", "2", "a")),
        (" graph.edges[ 1 ] ", ("graph", "edges", 1)),
    ],
)
def test_paths_parse(text, tokens):
    assert parse_path(text) == tokens


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("", "empty"),
        ("time..dt", "segment ''"),
        ("[0].x", "starts with an index"),
        ("initial.x[a]", "not a key or a key followed by [index]s"),
    ],
)
def test_bad_paths_are_refused_with_the_fix(text, says):
    with pytest.raises(FieldPathError, match=r"e\.g\.|start with|dotted path|write") as err:
        parse_path(text)
    assert says in str(err.value)


def test_values_split_outside_brackets_and_quotes_and_parse_as_yaml():
    parts = split_values("0.002,[1, 2],'a,b',{k: 1, j: 2},sqrt(3),true")
    assert parts == ["0.002", "[1, 2]", "'a,b'", "{k: 1, j: 2}", "sqrt(3)", "true"]
    values = [parse_value(p) for p in parts]
    assert values == [0.002, [1, 2], "a,b", {"k": 1, "j": 2}, "sqrt(3)", True]
    assert isinstance(parse_value("4"), int) and isinstance(parse_value("1e-3"), float)


@pytest.mark.parametrize(("option", "says"), [("time.dt", "PATH=V1,V2"), ("time.dt=1,,2", "empty")])
def test_bad_set_options_say_what_to_write(option, says):
    with pytest.raises(FieldPathError, match=says):
        parse_axis(option)


def test_get_and_set_address_lists_int_keys_and_create_mappings(run_a):
    original = copy.deepcopy(run_a)
    assert get_field(run_a, parse_path("initial.x[2][0]")) == 1
    assert get_field(run_a, parse_path("initial.x.2.0")) == 1
    doc = with_field(run_a, parse_path("initial.x[2][0]"), 1.5)
    assert doc["initial"]["x"][2] == [1.5, 0.5]
    assert run_a == original  # a copy: the base document is untouched
    doc = with_field(run_a, parse_path("plant.per_agent.2.a"), 2)
    assert doc["plant"]["per_agent"] == {2: {"a": 2}}  # int key, as YAML reads `2:`
    assert get_field(doc, parse_path("plant.per_agent.2.a")) == 2
    doc = with_field(run_a, parse_path("brand.new.field"), [1, 2])
    assert doc["brand"] == {"new": {"field": [1, 2]}}
    assert not has_field(run_a, parse_path("brand.new"))
    assert path_text(parse_path("initial.x.2.0")) == "initial.x.2.0"
    assert path_text(("initial", "x", 2, 0)) == "initial.x[2][0]"


@pytest.mark.parametrize(
    ("path", "says"),
    [
        ("initial.x[7][0]", "has 5 entries, so index 7 does not exist (use 0..4)"),
        ("time.dt.sub", "is a float (0.001), so it has no field 'sub'"),
        ("initial.x.first", "is a list: address its entries by index"),
        ("time[0]", "is a mapping, not a list"),
        ("missing[0]", "missing does not exist, so it has no entry [0]"),
    ],
)
def test_set_refuses_paths_it_cannot_make(run_a, path, says):
    with pytest.raises(FieldPathError) as err:
        with_field(run_a, parse_path(path), 1)
    assert says in str(err.value)


def test_axes_on_known_missing_and_unknown_fields(run_a):
    axes = parse_axes(
        ["time.dt=0.004,0.002", "controller.observer_gain=10,20", "time.dtt=1", "initial.x[9]=0"]
    )
    problems = [str(p) for p in axis_problems(run_a, axes, "a.yaml")]
    # time.dt exists; controller.observer_gain is absent from run A but a field the reader
    # knows (created); time.dtt is not a field; initial.x has no entry 9.
    assert len(problems) == 2, problems
    assert problems[0].startswith("--set 'time.dtt=1': time.dtt is not a field the scenario")
    assert "Fix: use one of: dt, duration" in problems[0]
    assert problems[1].startswith("--set 'initial.x[9]=0': initial.x has 5 entries")
    top = [
        str(p) for p in axis_problems(run_a, parse_axes(["no_such_section.sigma=0.1"]), "a.yaml")
    ]
    assert len(top) == 1 and "scenario.no_such_section is not a known field" in top[0]


def test_set_axes_twice_or_never_is_refused():
    with pytest.raises(SweepInputError, match="swept twice; give all its values in one --set"):
        parse_axes(["time.dt=1", "time.dt=2"])
    with pytest.raises(SweepInputError, match="no --set given"):
        parse_axes([])


def test_grid_is_the_product_with_the_last_axis_fastest(run_a):
    axes = parse_axes(["time.duration=10,20", "time.dt=0.004,0.002,0.001", "agents=5"])
    points = grid_points(run_a, axes)
    assert [p.values for p in points][:2] == [
        (("time.duration", 10), ("time.dt", 0.004), ("agents", 5)),
        (("time.duration", 10), ("time.dt", 0.002), ("agents", 5)),
    ]
    assert len(points) == 6 and len({p.name for p in points}) == 6
    assert points[5].name == "005_time.duration=20_time.dt=0.001"  # constants not in names
    for p in points:
        s = parse_scenario(p.doc)
        assert (s.duration, s.dt) == (p.values[0][1], p.values[1][1])
    negative = grid_points(run_a, parse_axes(["time.dt=-1,0.001"]))
    assert negative[0].name == "000_time.dt=-1"
