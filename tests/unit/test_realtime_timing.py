"""Realtime mode's ROS-free parts: hold bookkeeping, timer statistics, resampling, the
scenario's realtime: section, the realtime node parameters and the effective hold."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from binform_agent.parameters import from_parameters as agent_from_parameters
from binform_common.timing import (
    HeldInput,
    Histogram,
    HoldBook,
    TickClock,
    period_ns,
    steps_due,
    wall_period_ns,
)
from binform_sim.analysis.realtime import effective_hold_s, mean_ages, realtime_block
from binform_sim.bag.resample import grid_ns, sample_age_s, zero_order_hold
from binform_sim.run.plan import RunOptions, node_parameters
from binform_sim.scenario import ScenarioError, parse_scenario
from binform_sim.scenario.realtime import RealtimeRates, default_rates
from support import PAPER

MS = 1_000_000


def paper_a(**realtime: object) -> dict:
    doc = yaml.safe_load((PAPER / "a_leader_only.yaml").read_text())
    if realtime:
        doc["realtime"] = dict(realtime)
    return doc


# -- zero-order hold bookkeeping ------------------------------------------------------------
def test_held_input_keeps_the_newest_and_counts_late_held_and_stale() -> None:
    held = HeldInput("/edge_1/sign", source_period_ns=10 * MS)
    assert held.receive(20 * MS, "a")
    assert not held.receive(10 * MS, "old")  # out of order: dropped, counted late
    assert held.value == "a" and held.late == 1
    assert held.receive(20 * MS, "b")  # same stamp (a clock that did not advance): replaces
    assert held.use(25 * MS, own_period_ns=10 * MS) == "b"
    assert held.use(35 * MS, own_period_ns=10 * MS) == "b"  # nothing new: held
    assert held.use(55 * MS, own_period_ns=10 * MS) == "b"  # 35 ms old > 2 x 10 + 10: stale
    assert (held.fresh, held.held, held.stale, held.received) == (1, 2, 1, 3)
    assert held.age.count == 3 and held.age.max_ns == 35 * MS
    assert held.age.summary()["mean_s"] == pytest.approx(0.01833, abs=1e-5)


def test_hold_book_waits_for_every_input_once_then_never() -> None:
    book = HoldBook(own_period_ns=10 * MS)
    sign = book.add("/edge_1/sign", 10 * MS)
    book.add("/agent_1/velocity_error", 10 * MS, initial=(0.0, 0.0))
    assert book.missing() == ["/edge_1/sign"]
    assert book.use(5 * MS) is None and book.not_ready == 1
    book.receive(sign, 8 * MS, (1.0, -1.0))
    assert book.use(10 * MS) == [(1.0, -1.0), (0.0, 0.0)]
    totals = book.totals()
    assert totals["not_ready"] == 1 and totals["fresh"] == 2
    assert book.age().count == 2 and book.age().max_ns == 10 * MS  # the initial value: t = 0


def test_a_command_older_than_the_timeout_falls_back_to_zero() -> None:
    book = HoldBook(own_period_ns=2 * MS, timeout_ns=500 * MS)  # the plant: 0.5 s cmd timeout
    cmd = book.add("/agent_3/cmd_vel", 10 * MS, initial=(0.0, 0.0))
    book.receive(cmd, 100 * MS, (1.0, 2.0))
    assert book.use(300 * MS) == [(1.0, 2.0)]  # 0.2 s old: held
    assert book.use(700 * MS) == [(0.0, 0.0)]  # 0.6 s old: the agent is gone, stop
    book.receive(cmd, 710 * MS, (3.0, 4.0))  # it is back
    assert book.use(712 * MS) == [(3.0, 4.0)]
    assert book.totals()["expired"] == 1 and book.inputs[0].stale == 2  # 0.2 and 0.6 s old


def test_histogram_quantiles() -> None:
    h = Histogram()
    for value in range(1, 101):
        h.add(value * MS)
    assert h.quantile(0.5) == pytest.approx(0.050, abs=2e-4)
    assert h.quantile(0.99) == pytest.approx(0.099, abs=2e-4)
    assert h.summary()["max_s"] == pytest.approx(0.1)
    assert math.isnan(Histogram().quantile(0.5))
    huge = Histogram()
    huge.add(10 * 10**9)  # beyond the last bin: the max, not the bin edge
    assert huge.quantile(0.99) == pytest.approx(10.0)


def test_tick_clock_counts_jitter_lost_ticks_and_overruns() -> None:
    clock = TickClock(period_wall_ns=10 * MS, real_time_factor=0.5)
    for t in (0, 10, 21, 30, 60):  # 60: two ticks (40, 50) lost
        clock.tick(t * MS)
    clock.worked(12 * MS)  # a tick whose work outlasted the period
    s = clock.summary()
    assert s["ticks"] == 5 and s["lost_ticks"] == 2 and s["overruns"] == 2
    # deviations 0, 1, 1, 20 ms of wall time, in simulation time x 0.5
    assert s["jitter_max_s"] == pytest.approx(0.010)
    assert s["jitter_rms_s"] == pytest.approx(0.5e-3 * math.sqrt((0 + 1 + 1 + 400) / 4))


def test_rates_periods_and_due_steps() -> None:
    assert period_ns(100) == 10 * MS and period_ns(250) == 4 * MS
    with pytest.raises(ValueError, match="whole number of nanoseconds"):
        period_ns(3e8)
    with pytest.raises(ValueError, match="positive"):
        period_ns(0)
    assert wall_period_ns(2 * MS, 0.5) == 4 * MS
    with pytest.raises(ValueError, match="real_time_factor"):
        wall_period_ns(2 * MS, 0)
    assert steps_due(10 * MS, 0.5, 2 * MS) == 2  # 10 ms of wall at r = 0.5: 5 ms of sim
    assert steps_due(3 * MS, 1.0, 2 * MS) == 1


# -- resampling -------------------------------------------------------------------------
def test_zero_order_hold_onto_a_grid() -> None:
    stamps = np.array([30, 0, 10, 10], dtype=np.int64) * MS  # unsorted; a tie at 10
    values = np.array([[3.0], [0.0], [1.0], [1.5]])
    grid = grid_ns(5 * MS, 40 * MS)
    assert grid.tolist() == [i * 5 * MS for i in range(9)]
    held = zero_order_hold(stamps, values, grid)[:, 0]
    assert held.tolist() == [0.0, 0.0, 1.5, 1.5, 1.5, 1.5, 3.0, 3.0, 3.0]
    late = zero_order_hold(np.array([12 * MS]), np.array([[7.0]]), grid)[:, 0]
    assert np.isnan(late[:3]).all() and (late[3:] == 7.0).all()
    ages = sample_age_s(stamps, grid)
    assert ages[3] == pytest.approx(0.005) and ages[8] == pytest.approx(0.010)
    with pytest.raises(ValueError, match="positive"):
        grid_ns(0, 10)


# -- the scenario's realtime: section ----------------------------------------------------------
def test_realtime_section_defaults_and_values() -> None:
    s = parse_scenario(paper_a())
    assert s.realtime is None and s.rates == default_rates(0.001)
    assert s.rates == RealtimeRates(1000.0, 100.0, 100.0, 100.0, 1.0)
    s = parse_scenario(paper_a(plant_rate_hz=500, sensor_rate_hz=50, real_time_factor="1/2"))
    assert s.realtime == RealtimeRates(500.0, 50.0, 50.0, 100.0, 0.5)
    assert s.rates.odom_every == 10 and s.rates.plant_steps(s.duration) == 15000


@pytest.mark.parametrize(
    ("section", "field", "words"),
    [
        ({"control_rate_hz": 2000}, "realtime.control_rate_hz", "faster than the plant"),
        ({"odom_rate_hz": 300}, "realtime.odom_rate_hz", "whole number of plant steps"),
        ({"real_time_factor": 0}, "realtime.real_time_factor", "must be positive"),
        ({"real_time_factor": 10}, "realtime.real_time_factor", "wall second"),
        ({"sensor_rate_hz": "fast"}, "realtime.sensor_rate_hz", "as a number"),
        ({"control_rate_hz": 3e8}, "realtime.control_rate_hz", "faster than the plant"),
        ({"plant_rate_hz": 3e8}, "realtime.plant_rate_hz", "whole number of nanoseconds"),
        ({"plant_rate_hz": 0.16}, "realtime.plant_rate_hz", "time.duration"),
        ({"rate": 5}, "realtime.rate", "not a known field"),
        ({"command_timeout_s": 0.01}, "realtime.command_timeout_s", "two control periods"),
    ],
)
def test_bad_realtime_sections_are_refused_naming_the_field(section, field, words) -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(paper_a(**section))
    text = str(info.value)
    assert field in text and words in text and "Fix:" in text


def test_a_lockstep_scenario_is_not_refused_for_realtime_defaults() -> None:
    doc = paper_a()
    doc["time"] = {"dt": 1e-4, "duration": 1}  # 10 kHz: too fast for a realtime plant timer
    assert parse_scenario(doc).rates.plant_rate_hz == pytest.approx(1e4)


# -- realtime node parameters ---------------------------------------------------------------
def test_realtime_parameters_give_each_node_its_own_period(tmp_path) -> None:
    s = parse_scenario(paper_a(plant_rate_hz=500, sensor_rate_hz=50, control_rate_hz=100))
    params = node_parameters(s, RunOptions(out=tmp_path, mode="realtime"), "text")
    for name, p in params.items():
        assert p["mode"] == "realtime" and p["real_time_factor"] == 1.0, name
        assert p["clock_period_s"] == pytest.approx(0.02), name
    agent = params["agent_2"]
    assert agent["dt"] == pytest.approx(0.01) and agent["steps"] == 3000
    assert agent["input_period_s"] == pytest.approx(0.02)  # signs at the sensor rate
    assert agent_from_parameters(agent).dt == pytest.approx(0.01)  # discretized at T_c
    assert params["coarse_sensor"]["dt"] == pytest.approx(0.02)
    plant = params["plant_sim"]
    assert plant["dt"] == pytest.approx(0.002) and plant["steps"] == 15000
    assert plant["odom_every"] == 10 and plant["input_period_s"] == pytest.approx(0.01)
    assert plant["input_timeout_s"] == 0.5 and "input_timeout_s" not in agent
    recorded = params["recorder"]["topics"]
    assert "/binform/realtime/agent_3" in recorded and "/binform/realtime/plant_sim" in recorded
    assert "/binform/realtime/recorder" not in recorded
    lockstep = node_parameters(s, RunOptions(out=tmp_path), "text")
    assert "mode" not in lockstep["agent_2"] and lockstep["agent_2"]["dt"] == 0.001


# -- the effective hold -------------------------------------------------------------------
def test_effective_hold_from_the_mean_ages() -> None:
    nodes = {
        "agent_1": {"age_at_use": {"mean_s": 0.008}},
        "agent_2": {"age_at_use": {"mean_s": 0.010}},
        "coarse_sensor": {"age_at_use": {"mean_s": 0.004}, "ticks": 7},
        "plant_sim": {"age_mean": 0.006, "ticks": 9, "overruns": 1},  # a diagnostics message
    }
    ages = mean_ages(nodes)
    assert ages["signs_at_agents_s"] == pytest.approx(0.009)
    assert effective_hold_s(0.01, ages) == pytest.approx(0.01 + 2 * 0.019)
    block = realtime_block(nodes, 100.0, tail_max=0.96)
    assert block["band_per_hold"] == pytest.approx(0.96 / 0.048)
    assert block["counts"]["plant_sim"] == {"ticks": 9, "overruns": 1}
    missing = copy.deepcopy(nodes)
    del missing["plant_sim"]
    assert effective_hold_s(0.01, mean_ages(missing)) is None
