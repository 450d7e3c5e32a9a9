"""The one numeric reader of scenarios (binform_sim.scenario.numbers), what validation decides
of the run's horizon (binform_sim.scenario.horizon), and what a run that overflows anyway
ends with (binform_sim.run.finite, the figures): issue 33, items 1-3."""

from __future__ import annotations

import dataclasses
import io
import math
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest
import yaml

from binform_common.plant_model import PlantModel
from binform_sim.analysis.figures import unplottable
from binform_sim.cli import main
from binform_sim.plant.dynamics import MAX_RUN_SUBSTEPS, rk4_substeps
from binform_sim.run.finite import first_non_finite
from binform_sim.run.reference import run_reference
from binform_sim.scenario import ScenarioError, parse_scenario
from binform_sim.scenario.horizon import MAX_SUBSTEPS, substeps_bound
from binform_sim.scenario.numbers import MAX_MAGNITUDE, Whole, number
from conftest import PAPER

RUN_D = yaml.safe_load((PAPER / "d_sec5_observer.yaml").read_text())


def short(doc: dict, steps: int = 5, **changes) -> dict:
    out = yaml.safe_load(yaml.safe_dump(doc))
    out["time"]["duration"] = steps * out["time"]["dt"]
    out.update(changes)
    return out


@pytest.mark.parametrize(
    ("value", "words"),
    [
        (10**399, "an integer of 400 digits is beyond the limit"),
        (-(10**13), "beyond the limit of 1e+12"),
        (1e300, "beyond the limit"),
        (float("nan"), "not finite"),
        (float("-inf"), "not finite"),
        ("10**400", "cannot read"),
        ("9**9**9", "cannot read"),
        ("(-1)**0.5", "not a real number"),
        ("1e13", "beyond the limit"),
        (True, "expected a number"),
        ([1], "expected a number"),
    ],
)
def test_a_number_beyond_what_a_scenario_holds_is_a_value_error(value, words) -> None:
    with pytest.raises(ValueError, match=None) as error:
        number(value)
    assert words in str(error.value) and len(str(error.value)) < 200


def test_numbers_within_the_limit_are_read_exactly() -> None:
    assert number(10**12) == MAX_MAGNITUDE and number("-2 - sqrt(3)") == -2 - math.sqrt(3)
    assert number(1e-300) == 1e-300 and number(-0.0) == 0.0


def test_a_whole_number_is_compared_exactly_whatever_its_size() -> None:
    agents = Whole(2, 10_000)
    assert agents(10_000) == 10_000 and agents(5.0) == 5 and agents("2*3") == 6
    for bad in (10**399, 10_001, 1e30, 2.5, float("inf"), 1):
        with pytest.raises(ValueError, match="from 2 to 10000"):
            agents(bad)


def test_the_substep_bound_is_what_the_run_takes_at_the_paper_values() -> None:
    """Paper run D with cubic plants (c = 5): one RK4 sub-step per step at the start, as at
    the bound over the run; a = 1e6 needs more than MAX_SUBSTEPS and is refused."""
    doc = short(RUN_D, plant={**RUN_D["plant"], "model": "cubic", "c": 5})
    s = parse_scenario(doc)
    rate_at_start = s.plant_config().plants()[1].rate_bound(s.xi0[1])
    assert substeps_bound(s, 2, degree=3) == rk4_substeps(rate_at_start, s.dt) == 1
    doc["plant"]["a"] = 1e6
    with pytest.raises(ScenarioError, match=f"more than {MAX_SUBSTEPS} per step"):
        parse_scenario(doc)


def test_an_exosystem_that_grows_past_the_horizon_is_refused() -> None:
    """Phi skew within the tolerance of validation (1e-9 relative) but growing as e^(0.4 t):
    over 2000 s its output passes 1e150; over 20 s it does not."""
    doc = short(RUN_D)
    doc["validation"] = {"require_guarantee": False}
    doc["reference_velocity"] = {
        **doc["reference_velocity"],
        "known_to": "all",
        "Phi": [[0.4, 1e9], [-1e9, 0.4]],
    }
    del doc["reference_velocity"]["leader"]
    doc["time"] = {"dt": 0.001, "duration": 20}
    parse_scenario(doc)
    doc["time"]["duration"] = 2000
    with pytest.raises(ScenarioError, match=r"reference_velocity\.Phi: lets the output"):
        parse_scenario(doc)


def test_rk4_substeps_never_loop_without_end() -> None:
    assert rk4_substeps(math.inf, 1e-3) == 1 and rk4_substeps(math.nan, 1e-3) == 1
    assert rk4_substeps(1e300, 1e-3) == MAX_RUN_SUBSTEPS and rk4_substeps(1.0, 1e-3) == 1


def overflowing() -> object:
    """Paper run D with cubic plants of b = c = 1e200: states no scenario file may give
    (validation refuses them), built past it, to run the loop into an overflow."""
    s = parse_scenario(short(RUN_D))
    huge = tuple(PlantModel("cubic", a=1.0, b=1e200, c=1e200) for _ in s.plants)
    return dataclasses.replace(s, plants=huge)


def test_the_first_non_finite_sample_names_agent_step_and_signal() -> None:
    with np.errstate(all="ignore"):
        finite = run_reference(parse_scenario(short(RUN_D)))
        bad = run_reference(overflowing())
    assert first_non_finite(finite) is None  # NaN marks "none" in eta, theta (no estimate)
    found = first_non_finite(bad)
    assert found is not None and (found.field, found.step, found.agent) == ("xi", 1, 1)
    assert not np.isfinite(bad.xi[1, 0]).all() and np.isfinite(bad.xi[0]).all()
    assert "agent 1's xi is " in found.describe() and "at step 1" in found.describe()


def test_reference_ends_1_with_one_line_when_the_run_overflows(monkeypatch, tmp_path) -> None:
    """The reference command, given a scenario whose run overflows: exit 1, one error line
    naming the agent, the step and the signal, nothing written (no figures of infinities)."""
    import binform_sim.commands.reference as command

    scenario = overflowing()
    monkeypatch.setattr(command, "load_changed", lambda path, sets: (scenario, ""))
    err = io.StringIO()
    with redirect_stderr(err), redirect_stdout(io.StringIO()):
        code = main(["reference", "unused.yaml", "--out", str(tmp_path / "out"), "--quiet"])
    errors = [line for line in err.getvalue().splitlines() if line.startswith("error:")]
    assert code == 1 and len(errors) == 1, err.getvalue()
    assert (
        "agent 1's xi" in errors[0] and "step 1" in errors[0] and "Traceback" not in err.getvalue()
    )
    assert not (tmp_path / "out").exists()


def test_analysis_of_huge_values_draws_no_figure_and_says_why(tmp_path: Path) -> None:
    """A run directory whose positions are 1e300 (matplotlib: "Axis limits cannot be NaN or
    Inf") or infinite: analyze ends 0, its report says why there is no figure."""
    s = parse_scenario(short(RUN_D))
    t = run_reference(s)
    assert unplottable(t) is None
    for value, words in ((1e300, "x reaches 1e+300"), (math.inf, "agent 1's x is inf at step 2")):
        out = tmp_path / str(value)
        out.mkdir()
        t.x[2:] = value
        t.xi[3:] = value
        t.save(out / "trajectory.npz")
        (out / "scenario.yaml").write_text(yaml.safe_dump(short(RUN_D)))
        with redirect_stdout(io.StringIO()) as said, redirect_stderr(io.StringIO()) as err:
            assert main(["analyze", str(out)]) == 0
        assert f"no figure drawn: {words}" in said.getvalue(), said.getvalue()
        assert not list(out.glob("figures/*.png")) and words in (out / "report.md").read_text()
        assert "Warning" not in err.getvalue(), err.getvalue()
