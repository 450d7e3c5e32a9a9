"""The paper's four simulations (Sec. 6) reproduce what its results prove.

The theory is for continuous time; a digital loop holds each sign for dt, so errors settle in
a band instead of at zero. Thresholds, for dt = 1e-3 and T = 30 s:
- formation: the band of |z~| is O(dt) (test_formation_band_is_first_order_in_dt measures
  it). The slowest of the four runs settles by t ~ 15 s, so the last 10 % (27-30 s) is inside
  the band, and 0.05 = 50 dt leaves the band (~30 dt measured) a margin of more than 1.5x;
- signals the paper proves convergent (xi, eta~, theta~, xi~): in the sampled loop they end in
  a chattering band whose size is set by g |u| dt times the length of the sign limit cycle,
  not by dt alone. The report's thresholds apply (binform_sim.analysis.claims, one place for
  both): "converged" when the tail max is at most REL_CONVERGED of the peak, "shrinking" when
  at most REL_SHRINKING. Run D's observer errors are shrinking at T = 30 s, not converged: the
  error system's slowest mode is about -0.05 1/s (test_math), so 30 s shrink it by about
  e^-1.5 = 0.22, and the report says so.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from binform_sim.analysis.claims import REL_CONVERGED, REL_SHRINKING
from binform_sim.analysis.metrics import compute_metrics
from binform_sim.run.reference import run_reference
from binform_sim.scenario import load_scenario, parse_scenario
from support import PAPER, PAPER_RUNS

CONVERGENT = {  # what each run's result proves converges (besides z~)
    "a_leader_only": ["xi", "eta_error"],  # Prop. 2
    "b_case1_constant_disturbance": ["xi", "eta_error", "theta_error"],  # Cor. 1
    "c_case2_harmonic_tree": ["xi"],  # Cor. 2
    "d_sec5_observer": ["xi", "eta_error"],  # Sec. 5
}
SHRINKING = {"d_sec5_observer": ["theta_error", "xi_error"]}  # Sec. 5: slow observer mode
_cache: dict[str, dict] = {}
# Each paper run's tests in an xdist group of their own (tests/conftest.py): the four 30 s
# reference runs are made on whichever worker is free, each once.
RUNS = [
    pytest.param(name, marks=pytest.mark.xdist_group(f"paper_run_{name}")) for name in PAPER_RUNS
]


def metrics_of(name: str) -> dict:
    if name not in _cache:
        _cache[name] = compute_metrics(run_reference(load_scenario(PAPER / f"{name}.yaml")))
    return _cache[name]


@pytest.mark.parametrize("name", RUNS)
def test_formation_is_reached(name):
    fe = metrics_of(name)["formation_error"]
    assert fe["initial"] > 1.0  # the agents start far from the formation
    assert fe["tail_max"] < 0.05
    assert fe["settling_time"] is not None and fe["settling_time"] < 27.0


@pytest.mark.parametrize("name", RUNS)
def test_proven_convergent_signals_end_well_below_their_peak(name):
    m = metrics_of(name)
    for signal in CONVERGENT[name]:
        summary = m[signal]
        assert summary is not None, f"{signal} missing in {name}"
        assert summary["tail_max"] <= REL_CONVERGED * summary["peak"], (signal, summary)
    for signal in SHRINKING.get(name, []):
        ratio = m[signal]["tail_max"] / m[signal]["peak"]
        assert REL_CONVERGED < ratio <= REL_SHRINKING, (signal, ratio)


@pytest.mark.xdist_group("paper_run_c_case2_harmonic_tree")
def test_case_ii_has_no_velocity_model_and_keeps_disturbance_state():
    m = metrics_of("c_case2_harmonic_tree")
    assert m["eta_error"] is None  # v* known to all: no follower internal model
    assert m["theta_error"] is not None  # theta~ is recorded, but Cor. 2 claims nothing of it


@pytest.mark.parametrize("name", RUNS)
def test_sign_of_z1_keeps_switching_in_the_band(name):
    """Figs. 3/8/11/13: sign(z~_1) switches between +1 and -1 at a high rate."""
    rate = metrics_of(name)["sign_switches"]["tail_per_edge_per_second"][0]
    assert rate > 10.0, (name, rate)


@pytest.mark.xdist_group("paper_run_a_leader_only")
def test_formation_band_is_first_order_in_dt():
    base = load_scenario(PAPER / "a_leader_only.yaml")
    assert base.dt == 1e-3  # the paper's run: its metrics are those of the other tests
    steps = [4e-3, 2e-3, 1e-3]
    bands = [
        compute_metrics(run_reference(dataclasses.replace(base, dt=dt)))["formation_error"][
            "tail_max"
        ]
        for dt in steps[:-1]
    ] + [metrics_of("a_leader_only")["formation_error"]["tail_max"]]
    slope = np.polyfit(np.log(steps), np.log(bands), 1)[0]
    assert 0.7 <= slope <= 1.3, (bands, slope)


def triangle_case_i(known_to: str) -> dict:
    """3 agents in R^3, constant v* and constant disturbances (Case I's data)."""
    velocity = {
        "known_to": known_to,
        "Phi": {"zeros": [3, 3]},
        "Gamma": {"eye": 3},
        "G": {"eye": 3},
        "w0": [1, 1, 0.5],
        "eta0": 0,
    }
    if known_to == "leader":
        velocity["leader"] = 1
    return {
        "name": f"triangle_{known_to}",
        "dimension": 3,
        "agents": 3,
        "graph": {"edges": [[2, 1], [3, 2], [1, 3]]},
        "formation": {"positions": [[0, 0, 0], [2, 0, 0], [1, "sqrt(3)", 0.5]]},
        "initial": {"x": [[0.5, -0.5, 0.2], [0.5, 1, -0.3], [1, 0.5, 0.7]], "xi": 0},
        "plant": {"model": "linear", "a": 1, "b": 1},
        "reference_velocity": velocity,
        "disturbance": {
            "Phi": {"zeros": [3, 3]},
            "Gamma": {"eye": 3},
            "G": {"eye": 3},
            "theta0": 0,
            "per_agent": {
                1: {"w0": [0.5, -0.8, 0.3]},
                2: {"w0": [0.9, 0.2, -0.6]},
                3: {"w0": [-0.4, 0.7, 1.0]},
            },
        },
        "controller": {"variant": "internal_model"},
        "validation": {"require_guarantee": False},
        "time": {"dt": 0.002, "duration": 40},
    }


def test_case_i_needs_the_followers_velocity_model():
    """Cor. 1's theta~ -> 0 comes from the followers' internal model (eta~' = 0 forces
    (B (x) I) w = 0). With v* known to all there is none: the zero-sum part of theta~ is
    unobservable on the sliding surface and stays put, which is why validation refuses
    that combination (test_validation)."""
    leader = compute_metrics(run_reference(parse_scenario(triangle_case_i("leader"))))
    known = compute_metrics(run_reference(parse_scenario(triangle_case_i("all"))))
    assert leader["theta_error"]["tail_max"] < 0.05 * leader["theta_error"]["peak"]
    assert known["theta_error"]["tail_max"] > 0.9 * known["theta_error"]["peak"]
    assert known["formation_error"]["tail_max"] < 0.05  # z~ converges all the same here
