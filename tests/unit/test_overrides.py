"""``--set PATH=VALUE`` on run and reference (binform_sim.scenario.overrides): a field changed
for one run, checked as sweep checks its axes, and recorded as the run's scenario."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from binform_sim.cli import main
from binform_sim.scenario import ScenarioError, load_scenario, parse_scenario
from binform_sim.scenario.overrides import changes, load_changed
from binform_sim.scenario.text import parse_yaml
from support import PAPER

RUN_A = PAPER / "a_leader_only.yaml"


def test_a_change_applies_and_the_recorded_text_reads_as_the_same_scenario() -> None:
    original = load_scenario(RUN_A)
    changed, text = load_changed(RUN_A, ["time.duration=2", "initial.x[2][0]=1.5"])
    assert changed.duration == 2 and changed.x0[2][0] == 1.5
    assert changed.dt == original.dt and changed.edges == original.edges  # nothing else
    assert text.splitlines()[0] == (f"# {RUN_A} with --set time.duration=2 initial.x[2][0]=1.5")
    doc, problems = parse_yaml(text)
    assert problems == []
    again = parse_scenario(doc, "recorded")
    assert again.duration == 2 and again.x0[2][0] == 1.5 and again.steps == changed.steps


def test_a_launch_scripts_mapping_is_the_same_change_as_the_option() -> None:
    assert changes({"time.duration": 2, "initial.x[2]": [1.5, 0], "name": "a,b"}) == [
        "time.duration=2",
        "initial.x[2]=[1.5, 0]",
        'name="a,b"',
    ]
    by_mapping = load_changed(RUN_A, {"time.duration": 2, "initial.x[2]": [1.5, 0]})[0]
    by_option = load_changed(RUN_A, ["time.duration=2", "initial.x[2]=[1.5, 0]"])[0]
    assert by_mapping.steps == by_option.steps and (by_mapping.x0 == by_option.x0).all()


def test_no_change_keeps_the_files_own_text() -> None:
    scenario, text = load_changed(RUN_A, [])
    assert text == RUN_A.read_text() and scenario.steps == load_scenario(RUN_A).steps


def test_a_field_the_file_lacks_but_the_reader_knows_is_created() -> None:
    changed, _ = load_changed(RUN_A, ["sensing.default.noise=0.01"])
    assert changed.sensing is not None and len(changed.sensing.edges) == changed.m
    assert {e.noise for e in changed.sensing.edges} == {0.01}  # every edge, the value given
    assert all(replace(e, noise=0.0).ideal for e in changed.sensing.edges)  # nothing else


@pytest.mark.parametrize(
    ("option", "words"),
    [
        ("time.dt=0.001,0.002", "gives 2 values; a run takes one per field. Fix: give one"),
        ("time.dtt=1", "time.dtt is not a field the scenario can hold"),
        ("initial.x[9]=0", "initial.x has 5 entries"),
        ("time.duration", "give PATH=V1,V2"),
        ("time.duration=-1", "time.duration"),  # the reader's own message for the value
    ],
)
def test_a_bad_change_is_refused_naming_it(option: str, words: str) -> None:
    with pytest.raises(ScenarioError, match=None) as error:
        load_changed(RUN_A, [option])
    assert words in str(error.value), str(error.value)


def test_every_bad_change_is_named_at_once() -> None:
    with pytest.raises(ScenarioError) as error:
        load_changed(RUN_A, ["time.dtt=1", "time.dt=1,2"])
    assert len(error.value.problems) == 2


def test_cli_reference_records_the_changed_scenario(tmp_path: Path, capsys) -> None:
    out = tmp_path / "ref"
    code = main(
        ["reference", str(RUN_A), "--set", "time.duration=0.2", "--quiet", "--out", str(out)]
    )
    assert code == 0, capsys.readouterr().err
    assert load_scenario(out / "scenario.yaml").duration == 0.2
    assert json.loads((out / "metrics.json").read_text())["run"]["set"] == ["time.duration=0.2"]
    assert (
        main(["reference", str(RUN_A), "--set", "time.dt=1,2", "--out", str(tmp_path / "x")]) == 2
    )
    assert "a run takes one per field" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_a_launch_script_changes_fields_as_the_command_line_does(tmp_path: Path) -> None:
    from binform_sim.run.description import LaunchDescription

    run = LaunchDescription.from_scenario(RUN_A, tmp_path / "out", set={"time.duration": 0.5})
    assert run.scenario.duration == 0.5 and run.changes == ("time.duration=0.5",)
    assert run.scenario_text.startswith(f"# {RUN_A} with --set time.duration=0.5")
    with pytest.raises(ScenarioError, match="time.dtt is not a field"):
        LaunchDescription.from_scenario(RUN_A, tmp_path / "out", set=["time.dtt=1"])
