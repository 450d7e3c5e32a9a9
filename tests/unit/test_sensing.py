"""The sensing and communication models (binform_sensor.models): each law, the seeded streams,
what the agents may receive and hold, the scenario's sensing: section and the reference run
with the models."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from binform_agent.parameters import from_parameters as agent_from
from binform_agent.parameters import to_parameters as agent_to
from binform_common.inputs import SignAlphabet, held_signs, signs_problem
from binform_sensor.models import (
    EdgeModel,
    EdgeSensor,
    Sensing,
    SensingConfig,
    band_sign,
    dead_zone_sign,
    delivered,
    hysteresis_sign,
    in_transit,
    must_transmit,
)
from binform_sensor.parameters import from_parameters as sensor_from
from binform_sensor.parameters import to_parameters as sensor_to
from binform_sim.analysis.metrics import compute_metrics, messages_per_second
from binform_sim.commands.scenario_input import describe
from binform_sim.run.reference import run_reference
from binform_sim.scenario import ScenarioError, load_scenario, parse_scenario
from binform_sim.trajectory import held_over
from support import PAPER, ROOT

SENSING = ROOT / "config" / "sensing"
RUN_A = yaml.safe_load((PAPER / "a_leader_only.yaml").read_text())


def run_a(sensing: dict | None, duration: float = 0.5) -> dict:
    doc = yaml.safe_load(yaml.safe_dump(RUN_A))
    doc["time"]["duration"] = duration
    if sensing is not None:
        doc["sensing"] = sensing
    return doc


def one_edge(model: EdgeModel, z: np.ndarray, seed: int = 1, edge: int = 1) -> list:
    """What edge ``edge`` delivers at each step for z~ (steps, p); None where nothing."""
    sensor = EdgeSensor(model, seed, edge)
    return [sensor.step(row) for row in z]


# -- the laws ---------------------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-0.1, 0.1), min_size=2, max_size=60),
    st.floats(0.001, 0.05),
)
def test_hysteresis_switches_only_beyond_delta(values: list[float], delta: float) -> None:
    z = np.array(values)[:, None]
    out = [hysteresis_sign(z[0], None, delta)]
    for row in z[1:]:
        out.append(hysteresis_sign(row, out[-1], delta))
    s = np.array(out)[:, 0]
    assert set(s) <= {-1.0, 1.0}
    assert s[0] == (1.0 if z[0, 0] >= 0 else -1.0)
    for k in range(1, len(s)):
        if abs(z[k, 0]) >= delta:
            assert s[k] == math.copysign(1.0, z[k, 0])  # beyond +-delta: the sign
        else:
            assert s[k] == s[k - 1]  # inside the band: never switches


def test_hysteresis_holds_inside_the_band_where_the_sign_would_chatter() -> None:
    delta = 0.01
    z = np.array([0.02, 0.005, -0.005, 0.009, -0.0099, -0.01, 0.0, 0.0099, 0.01])[:, None]
    out = one_edge(EdgeModel(quantizer="hysteresis", delta=delta), z)
    assert [float(v[0]) for v in out] == [1, 1, 1, 1, 1, -1, -1, -1, 1]


def test_the_dead_zone_returns_zero_inside() -> None:
    z = np.array([-0.03, -0.02, -0.019, 0.0, 0.019, 0.02, 0.5])
    assert dead_zone_sign(z, 0.02).tolist() == [-1, -1, 0, 0, 0, 1, 1]


def test_the_band_is_arbitrary_inside_and_exact_outside() -> None:
    z = np.array([-0.5, -0.009, 0.0, 0.009, 0.01, 0.5])
    assert band_sign(z, 0.01, "adversarial", np.zeros(0)).tolist() == [-1, 1, -1, -1, 1, 1]
    assert band_sign(z, 0.01, "random", np.array([0.9, 0.1, 0.1, 0.9, 0.1, 0.1])).tolist() == [
        -1,
        -1,
        -1,
        1,
        1,
        1,
    ]
    # seeded: a fair coin inside, the sign outside
    inside = np.zeros((4000, 1))
    coin = np.array(one_edge(EdgeModel(band=0.01), inside))[:, 0]
    assert abs(coin.mean()) < 4 / math.sqrt(len(coin))
    outside = np.full((200, 1), -0.02)
    assert np.all(np.array(one_edge(EdgeModel(band=0.01), outside)) == -1.0)


def test_noise_is_seeded_per_edge_and_flips_the_sign_near_zero() -> None:
    z = np.zeros((3000, 2))
    a = one_edge(EdgeModel(noise=0.01), z, seed=5, edge=2)
    b = one_edge(EdgeModel(noise=0.01), z, seed=5, edge=2)
    c = one_edge(EdgeModel(noise=0.01), z, seed=5, edge=3)
    assert np.array_equal(np.array(a), np.array(b))
    assert not np.array_equal(np.array(a), np.array(c))
    assert abs(np.mean(np.array(a) == 1.0) - 0.5) < 0.05
    far = one_edge(EdgeModel(noise=0.01), np.full((300, 2), 1.0))
    assert np.all(np.array(far) == 1.0)  # 100 sigma away: never flipped


def test_dropout_frequency_is_within_a_statistical_bound_of_q() -> None:
    q, steps = 0.2, 20_000
    out = one_edge(EdgeModel(dropout=q), np.full((steps, 2), 0.3), seed=11)
    lost = sum(v is None for v in out[1:])
    bound = 4.5 * math.sqrt(q * (1 - q) * (steps - 1))  # binomial, 4.5 sigma
    assert abs(lost - q * (steps - 1)) < bound
    assert out[0] is not None  # the first value always reaches the agents


@pytest.mark.parametrize("d", [1, 3, 17])
def test_a_fixed_delay_shifts_the_signs_by_exactly_d_steps(d: int) -> None:
    rng = np.random.default_rng(3)
    z = rng.normal(size=(300, 2))
    ideal = np.where(z >= 0, 1.0, -1.0)
    out = one_edge(EdgeModel(delay=(d, d)), z)
    assert np.array_equal(out[0], ideal[0])  # the agents' first value
    assert all(v is None for v in out[1 : d + 1])  # nothing new yet (step 0's copy at d): hold
    assert np.array_equal(np.array(out[d + 1 :]), ideal[1:-d])
    held = [v for v in out if v is not None]  # each sample measured delivered once
    assert len(held) == len(z) - d and np.array_equal(np.array(held), ideal[: len(z) - d])


def test_random_delays_deliver_only_newer_samples_within_the_bounds() -> None:
    lo, hi = 2, 6
    sensor = EdgeSensor(EdgeModel(delay=(lo, hi)), 9, 1)
    newest, lags = -1, set()
    for k in range(2000):
        value = sensor.step(np.array([math.sin(k / 7.0)]))
        if value is not None and k > 0:
            measured = sensor.state.newest
            assert measured > newest  # never an older sample than one already delivered
            assert lo <= k - measured <= hi
            lags.add(k - measured)
            newest = measured
    assert lags == set(range(lo, hi + 1))


def test_the_delay_line_keeps_arrival_order_and_discards_stale_samples() -> None:
    one, two = np.array([1.0]), np.array([-1.0])
    line = in_transit(in_transit((), 8, 3, one), 7, 4, two)
    assert [(a, j) for a, j, _ in line] == [(7, 4), (8, 3)]
    got, rest = delivered(line, 7, -1)
    assert got is not None and got[0] == 4 and rest == line[1:]
    got, rest = delivered(rest, 8, 4)  # measured at 3, older than the 4 delivered: dropped
    assert got is None and rest == ()


def test_event_triggered_sending_publishes_only_on_change_and_at_the_heartbeat() -> None:
    heartbeat = 5
    z = np.array([1, 1, 1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 1, 1], dtype=float)[:, None]
    out = one_edge(EdgeModel(heartbeat=heartbeat), z)
    sent = [k for k, v in enumerate(out) if v is not None]
    assert sent == [0, 3, 8, 12]  # first, change, heartbeat (5 steps after 3), change
    assert all(np.array_equal(out[k], np.sign(z[k])) for k in sent)
    assert must_transmit(np.array([1.0]), None, 0, 5)
    assert not must_transmit(np.array([1.0]), np.array([1.0]), 4, 5)
    assert must_transmit(np.array([1.0]), np.array([1.0]), 5, 5)
    assert must_transmit(np.array([1.0, -1.0]), np.array([1.0, 1.0]), 1, 5)


def test_streams_are_independent_of_the_other_edges_and_of_the_other_laws() -> None:
    rng = np.random.default_rng(0)
    z = rng.normal(scale=0.01, size=(500, 3, 2))
    shared = EdgeModel(noise=0.01, dropout=0.3)
    a = Sensing(SensingConfig(4, (EdgeModel(), shared, EdgeModel(delay=(1, 3)))))
    b = Sensing(SensingConfig(4, (EdgeModel(band=0.1), shared, EdgeModel())))
    out_a = np.array([a.step(row) for row in z])
    out_b = np.array([b.step(row) for row in z])
    assert np.array_equal(out_a[:, 1], out_b[:, 1], equal_nan=True)
    # the dropout pattern does not depend on whether noise is on
    with_noise = one_edge(EdgeModel(noise=0.01, dropout=0.3), z[:, 0], seed=4, edge=2)
    without = one_edge(EdgeModel(dropout=0.3), z[:, 0], seed=4, edge=2)
    assert [v is None for v in with_noise] == [v is None for v in without]


# -- what the agents accept and hold ------------------------------------------------------------
def test_the_agents_accept_exactly_what_the_model_may_send() -> None:
    nan = math.nan
    ideal = SignAlphabet()
    assert ideal.check() is signs_problem
    dead, hold = SignAlphabet(zero=True), SignAlphabet(hold=True)
    both = SignAlphabet(zero=True, hold=True)
    assert dead.problem((0.0, -1.0)) is None and "0.0 on axis 1" in ideal.check()((0.0, 1.0))
    assert hold.problem((nan, nan)) is None and both.problem((nan, nan)) is None
    assert "nan on axis 1" in dead.problem((nan, nan))
    assert "0.0 on axis 2" in hold.problem((1.0, 0.0))
    assert "nan on axis 2" in both.problem((1.0, nan))  # a marker is NaN on every axis
    assert "0.5 on axis 1" in both.problem((0.5, 1.0))
    assert "+1, 0 or -1 (or NaN on every axis: hold)" in both.problem((2.0, 1.0))


def test_held_signs_keep_the_last_value_received() -> None:
    nan = math.nan
    first = held_signs(None, np.array([[1.0, -1.0], [-1.0, 1.0]]))
    second = held_signs(first, np.array([[nan, nan], [1.0, 1.0]]))
    assert second.tolist() == [[1.0, -1.0], [1.0, 1.0]]
    with pytest.raises(ValueError, match="before any sample"):
        held_signs(None, np.array([[nan, nan]]))
    received = np.array([[[1.0, 1.0]], [[nan, nan]], [[nan, nan]], [[-1.0, 1.0]], [[nan, nan]]])
    sent, held = held_over(received)
    assert sent[:, 0].tolist() == [1, 0, 0, 1, 0]
    assert held[:, 0].tolist() == [[1, 1], [1, 1], [1, 1], [-1, 1], [-1, 1]]


# -- the scenario and the parameters -----------------------------------------------------------
def test_example_scenarios_read_with_their_models() -> None:
    files = sorted(SENSING.glob("*.yaml"))
    assert len(files) >= 10
    for path in files:
        s = load_scenario(path)
        assert s.sensing is not None and len(s.sensing.edges) == s.m
    mixed = load_scenario(SENSING / "mixed.yaml").sensing
    assert mixed is not None and mixed.seed == 7
    assert mixed.edges[0] == EdgeModel(quantizer="hysteresis", delta=0.01, noise=0.005)
    assert mixed.edges[3] == EdgeModel(band=0.01, band_choice="adversarial", heartbeat=50)
    assert mixed.edges[4] == EdgeModel(delay=(1, 4), dropout=0.1)
    line = describe(load_scenario(SENSING / "mixed.yaml"))  # what binform validate prints
    assert "sensing (seed 7): edge 1: hysteresis, delta=0.01, noise=0.005; " in line
    assert "edge 5: sign, dropout=0.1, delay=1..4" in line
    assert "sensing" not in describe(load_scenario(PAPER / "a_leader_only.yaml"))


@pytest.mark.parametrize(
    ("sensing", "words"),
    [
        ({"seed": -1}, ("sensing.seed", "2^63")),
        ({"seed": True}, ("sensing.seed",)),
        ({"colour": 1}, ("sensing.colour", "is not a known field")),
        ({"default": {"quantizer": "fuzzy"}}, ("sensing.default.quantizer", "hysteresis")),
        ({"default": {"quantizer": "hysteresis"}}, ("sensing.default.delta", "is missing")),
        ({"default": {"delta": 0.1}}, ("sensing.default.delta", "applies only")),
        (
            {"default": {"quantizer": "dead_zone", "delta": 0.1, "band": {"epsilon": 0.1}}},
            ("sensing.default.band", "quantizer sign"),
        ),
        ({"default": {"band": {"epsilon": 0}}}, ("sensing.default.band.epsilon", "positive")),
        ({"default": {"band": {"epsilon": 1, "choice": "x"}}}, ("band.choice", "adversarial")),
        ({"default": {"noise": -1}}, ("sensing.default.noise", "negative")),
        ({"default": {"noise": ".inf"}}, ("sensing.default.noise",)),
        ({"default": {"dropout": 1}}, ("sensing.default.dropout", "probability")),
        ({"default": {"delay": -2}}, ("sensing.default.delay", "whole number")),
        ({"default": {"delay": 2.5}}, ("sensing.default.delay", "whole number")),
        ({"default": {"delay": {"min": 4, "max": 2}}}, ("sensing.default.delay", "min <= max")),
        ({"default": {"delay": 10**6}}, ("sensing.default.delay", "10000")),
        ({"default": {"event_triggered": {"heartbeat": 0}}}, ("event_triggered.heartbeat",)),
        ({"default": {"event_triggered": 5}}, ("event_triggered", "mapping")),
        ({"per_edge": {7: {"dropout": 0.1}}}, ("sensing.per_edge.7", "edges are 1..6")),
        ({"per_edge": {2: {"dropuot": 0.1}}}, ("sensing.per_edge.2.dropuot", "dropout")),
        ({"per_edge": [1, 2]}, ("sensing.per_edge", "edge numbers")),
        ("all", ("sensing", "mapping")),
    ],
)
def test_bad_sensing_sections_are_refused(sensing: object, words: tuple) -> None:
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(run_a(sensing))  # type: ignore[arg-type]
    for word in words:
        assert word in str(caught.value), str(caught.value)
    assert all(problem.fix for problem in caught.value.problems), str(caught.value)  # how to


def test_node_parameters_carry_the_models_and_nothing_without_them(tmp_path: Path) -> None:
    plain = parse_scenario(run_a(None))
    assert not any(k.startswith("sensing.") for k in sensor_to(plain.sensor_config()))
    assert "sign_zero" not in agent_to(plain.agent_config(3))
    s = load_scenario(SENSING / "mixed.yaml")
    back = sensor_from(sensor_to(s.sensor_config()))
    assert back.sensing == s.sensing
    agent = s.agent_config(3)  # edges 2 (band + dropout), 4 (band + events), 5 (delay)
    assert agent.edges == (2, 4, 5)
    assert agent.signs == (
        SignAlphabet(hold=True),
        SignAlphabet(hold=True),
        SignAlphabet(hold=True),
    )
    assert agent_from(agent_to(agent)).signs == agent.signs
    assert s.agent_config(4).edges == (3, 4, 6)
    assert s.agent_config(4).signs[0] == SignAlphabet(zero=True, hold=True)  # edge 3
    # the agent learns what its edges may send, never z* or another model parameter
    assert not any("z_star" in k or "delta" in k or "noise" in k for k in agent_to(agent))


# -- the reference run with the models ----------------------------------------------------------
def test_an_ideal_sensing_section_changes_nothing() -> None:
    base = run_reference(parse_scenario(run_a(None)))
    ideal = run_reference(parse_scenario(run_a({"seed": 3, "default": {"quantizer": "sign"}})))
    for name in ("x", "xi", "u", "signs", "sent"):
        assert np.array_equal(getattr(base, name), getattr(ideal, name)), name
    assert np.all(messages_per_second(base) == 1000.0)  # 1/dt
    empty = run_a(None)
    empty["sensing"] = None  # "sensing:" with nothing under it: no section
    assert parse_scenario(empty).sensing is None


def test_event_triggered_sending_costs_less_and_changes_nothing_else() -> None:
    base = run_reference(parse_scenario(run_a(None, duration=2.0)))
    events = run_reference(
        parse_scenario(run_a({"default": {"event_triggered": {"heartbeat": 100}}}, 2.0))
    )
    assert np.array_equal(base.x, events.x) and np.array_equal(base.signs, events.signs)
    rate = messages_per_second(events)
    assert np.all(rate < 1000.0) and np.all(rate >= 1000.0 / 100)
    metrics = compute_metrics(events)
    assert metrics["communication"]["messages_per_second_per_edge"] == rate.tolist()


def test_the_reference_run_with_models_is_deterministic_for_a_seed() -> None:
    doc = yaml.safe_load((SENSING / "mixed.yaml").read_text())
    doc["time"]["duration"] = 0.4
    a, b = (run_reference(parse_scenario(doc)) for _ in range(2))
    doc["sensing"]["seed"] = 8
    c = run_reference(parse_scenario(doc))
    assert np.array_equal(a.x, b.x) and np.array_equal(a.sent, b.sent)
    assert not np.array_equal(a.sent, c.sent)
    assert set(np.unique(a.signs[:, 2])) <= {-1.0, 0.0, 1.0}  # the dead zone's edge
    assert set(np.unique(np.delete(a.signs, 2, axis=1))) == {-1.0, 1.0}
    assert np.all(a.sent[:, 0] == 1) and not np.all(a.sent[:, 1] == 1)  # dropout on edge 2
