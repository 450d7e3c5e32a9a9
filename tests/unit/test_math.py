"""The ROS-free math against the equations it implements."""

from __future__ import annotations

import functools

import numpy as np

from binform_agent.controller import AgentController, AgentState
from binform_agent.formation import formation_input
from binform_agent.rejection import ObserverRejection
from binform_common.discretize import ZeroOrderHold, expm
from binform_common.exosystem import Exosystem
from binform_common.plant_model import PlantModel
from binform_sensor.models import sensed
from binform_sensor.quantizer import binary_sign, edge_errors
from binform_sim.plant.dynamics import AgentPlant, rk4_substeps, step_all
from binform_sim.scenario import load_scenario
from support import PAPER


def test_sign_of_zero_is_plus_one_and_values_are_exactly_unit():
    s = binary_sign(np.array([-2.0, -1e-300, 0.0, -0.0, 1e-300, 3.0]))
    assert s.tolist() == [-1.0, -1.0, 1.0, 1.0, 1.0, 1.0]


def test_edge_signs_compare_relative_position_with_its_target():
    x = np.array([[0.0, 0.0], [0.0, 3.0], [1.0, 1.0]])
    z_star = np.array([[0.5, 2.0], [1.0, -2.0], [2.0, 0.0]])
    z_error = edge_errors(x, heads=[1, 2, 0], tails=[0, 1, 2], z_star=z_star)
    signs = sensed(None, z_error)  # the ideal coarse sensor
    # z1 = (0, 3) vs (0.5, 2): (-1, +1); z2 = (1, -2) vs (1, -2): on the surface -> +1;
    # z3 = x1 - x3 = (-1, -1) vs (2, 0): (-1, -1)
    assert signs.tolist() == [[-1.0, 1.0], [1.0, 1.0], [-1.0, -1.0]]


def test_formation_input_is_minus_b_times_signs():
    b = np.array([1.0, -1.0, -1.0])  # agent 2 of the paper: head of edge 1, tail of 2 and 3
    signs = np.array([[1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    assert formation_input(b, signs).tolist() == [-(1 - 1 + 1), -(-1 - 1 - 1)]


def test_expm_matches_rotation_and_scalar_exponential():
    w = 2.0
    rot = expm(np.array([[0.0, w], [-w, 0.0]]) * 0.7)
    assert np.allclose(rot, [[np.cos(1.4), np.sin(1.4)], [-np.sin(1.4), np.cos(1.4)]], atol=1e-14)
    assert np.isclose(expm(np.array([[-30.0]]))[0, 0], np.exp(-30.0), rtol=1e-12)


def test_zero_order_hold_is_exact_for_a_held_input():
    a, b, dt = np.array([[-1.0]]), np.array([[1.0]]), 0.1
    zoh = ZeroOrderHold.of(a, b, dt)
    x1 = zoh.step(np.array([2.0]), np.array([3.0]))
    exact = 3.0 + (2.0 - 3.0) * np.exp(-dt)  # x' = -x + u, u = 3
    assert np.isclose(x1[0], exact, rtol=1e-14)


def test_linear_plant_exact_map_agrees_with_rk4_of_the_cubic_family_at_c0():
    dist = Exosystem(
        phi=np.array([[0.0, 2.0], [-2.0, 0.0]]),
        gamma=np.array([[0.5, 0.5]]),
        w0=np.array([0.1, 0.1]),
    )
    exact = AgentPlant(PlantModel("linear", a=3.0, b=2.0), p=1, dt=1e-2, disturbance=dist)
    rk4 = AgentPlant(
        PlantModel("cubic", a=3.0, b=2.0, c=0.0), p=1, dt=1e-2, disturbance=dist, substeps=20
    )
    s1 = s2 = exact.initial_state(np.array([1.0]), np.array([0.5]))
    for _ in range(100):
        s1 = exact.step(s1, np.array([1.0]), np.array([0.3]))
        s2 = rk4.step(s2, np.array([1.0]), np.array([0.3]))
    assert np.allclose(
        np.concatenate([s1.x, s1.xi, s1.w]), np.concatenate([s2.x, s2.xi, s2.w]), atol=1e-10
    )


def _controller(name: str, agent: int) -> AgentController:
    return AgentController(load_scenario(PAPER / f"{name}.yaml").agent_config(agent))


def test_follower_internal_model_integrates_the_formation_input():
    """eq. imv with Phi = 0, G = I: eta_{k+1} = eta_k + dt u^_k, and v^r = eta."""
    ctrl = _controller("a_leader_only", 3)
    assert ctrl.config.is_follower and ctrl.config.edges == (2, 4, 5)
    state = ctrl.initial_state()
    signs = np.array([[1.0, -1.0], [-1.0, -1.0], [1.0, 1.0]])
    cmd = ctrl.command(state, signs)
    assert np.array_equal(cmd.u_hat, -(np.array([1.0, -1.0, -1.0]) @ signs))
    nxt = ctrl.advance(state, np.zeros(2), cmd)
    assert np.allclose(nxt.velocity, state.velocity + 1e-3 * cmd.u_hat, atol=1e-15)
    assert np.array_equal(ctrl.command(nxt, signs).v_r, nxt.velocity)
    assert ctrl.config.state_layout() == (("eta", 2),)


def test_leader_knows_v_star_and_has_no_internal_model():
    ctrl = _controller("a_leader_only", 1)
    state = ctrl.initial_state()
    assert ctrl.config.state_layout() == ()  # no estimate to publish
    assert np.array_equal(ctrl.command(state, np.ones((1, 2))).v_r, [1.0, 1.0])


def test_disturbance_internal_model_uses_measured_velocity_error():
    """Prop. 3, Case I: theta_{k+1} = theta_k + dt y_k, u = u^ - theta."""
    ctrl = _controller("b_case1_constant_disturbance", 2)
    state = AgentState(velocity=np.zeros(2), rejection={"theta": np.array([1.0, 2.0])})
    cmd = ctrl.command(state, np.ones((3, 2)))
    assert np.array_equal(cmd.u, cmd.u_hat - np.array([1.0, 2.0]))
    y = np.array([0.5, -0.25])
    assert np.allclose(
        ctrl.advance(state, y, cmd).rejection["theta"],
        [1.0 + 1e-3 * 0.5, 2.0 - 1e-3 * 0.25],
        atol=1e-15,
    )
    assert ctrl.config.state_layout() == (("eta", 2), ("theta", 2))


@functools.cache  # the correct history serves two tests
def _observer_error_history(printed_erratum: bool, seconds: float = 60.0) -> tuple[float, ...]:
    """|(xi~, theta~)| of agent 2 of run D with its plant, signs held at +1.

    With ``printed_erratum`` the observer is fed g(u^ + Gamma theta) = g(u + 2 Gamma theta),
    the printed "rephrased" controller, instead of g(u + Gamma theta)."""
    s = load_scenario(PAPER / "d_sec5_observer.yaml")
    ctrl = AgentController(s.agent_config(2))
    plant = AgentPlant(s.plants[1], p=2, dt=s.dt, disturbance=s.disturbances[1].exosystem)
    ps, state = plant.initial_state(np.zeros(2), np.zeros(2)), ctrl.initial_state()
    signs = np.ones((3, 2))
    errors = []
    for _ in range(int(seconds / s.dt)):
        cmd = ctrl.command(state, signs)
        fed = cmd.u + 2 * cmd.d_hat if printed_erratum else cmd.u
        state = ctrl.advance(
            state, ps.xi, type(cmd)(u=fed, v_r=cmd.v_r, u_hat=cmd.u_hat, d_hat=cmd.d_hat)
        )
        ps = plant.step(ps, cmd.u, cmd.v_r)
        xi_hat, theta = state.rejection["xi_hat"], state.rejection["theta"]
        errors.append(float(np.linalg.norm(np.concatenate([ps.xi - xi_hat, theta - ps.w]))))
    return tuple(errors)


def test_observer_error_decays_at_the_rate_of_its_slowest_mode():
    """Sec. 5, eq. est.err.var: the error system is Hurwitz; its slowest eigenvalue for
    H = 50, g = 10 is about -0.05 1/s, so 60 s shrink the error by about e^-3 = 0.05."""
    s = load_scenario(PAPER / "d_sec5_observer.yaml")
    observer = s.agent_config(2).rejection
    assert isinstance(observer, ObserverRejection)
    assert observer.layout() == (("theta", s.disturbances[1].exosystem.size), ("xi_hat", 2))
    slowest = max(np.linalg.eigvals(observer.error_matrix()).real)
    assert -0.06 < slowest < -0.04
    errors = _observer_error_history(printed_erratum=False)
    assert errors[-1] < 0.1 * max(errors)


def test_erratum_3_the_printed_observer_input_does_not_converge():
    correct = _observer_error_history(printed_erratum=False)
    printed = _observer_error_history(printed_erratum=True)
    assert printed[-1] > 0.5 * max(printed) and printed[-1] > 5 * correct[-1]


def test_all_cubic_plants_at_once_agree_with_one_at_a_time():
    """plant.dynamics.step_all: the vectorized RK4 of the cubic family against each
    AgentPlant.step, with and without a disturbance, mixed with a linear plant."""
    rng = np.random.default_rng(2)
    harmonic = Exosystem(
        phi=np.kron(np.eye(2), [[0.0, 1.5], [-1.5, 0.0]]),
        gamma=np.kron(np.eye(2), [[0.5, 0.5]]),
        w0=rng.uniform(-1, 1, 4),
    )
    plants = [
        AgentPlant(PlantModel("cubic", a=2.0, b=3.0, c=0.7), p=2, dt=1e-2, disturbance=harmonic),
        AgentPlant(PlantModel("linear", a=1.0, b=1.0), p=2, dt=1e-2),
        AgentPlant(PlantModel("cubic", a=1.0, b=1.0, c=2.0), p=2, dt=1e-2),
        AgentPlant(PlantModel("cubic", a=0.5, b=2.0, c=0.1), p=2, dt=1e-2, disturbance=harmonic),
    ]
    states = [pl.initial_state(rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)) for pl in plants]
    one = list(states)
    for _ in range(50):
        us = [rng.uniform(-1, 1, 2) for _ in plants]
        vs = [rng.uniform(-1, 1, 2) for _ in plants]
        states = step_all(plants, states, us, vs)
        one = [pl.step(st, u, v) for pl, st, u, v in zip(plants, one, us, vs)]
    for a, b in zip(states, one):
        for field in ("x", "xi", "w"):
            assert np.allclose(getattr(a, field), getattr(b, field), rtol=0, atol=1e-12)
    assert np.array_equal(states[1].x, one[1].x)  # linear plants take the very same path


def test_rk4_substeps_from_the_accuracy_bound_match_a_fine_integration():
    """rk4_substeps: as few substeps as rate * h <= RK4_STEP allows (one at dt = 1 ms and
    a = 30), and the result agrees with 10 substeps per step (an RK4 error 10^4 times smaller
    than one substep's: the two differ by 7e-10, 10 and 40 substeps by 7e-14) to 1e-9 over
    1 s."""
    model = PlantModel("cubic", a=30.0, b=10.0, c=5.0)
    coarse = AgentPlant(model, p=2, dt=1e-3)
    fine = AgentPlant(model, p=2, dt=1e-3, substeps=10)
    assert rk4_substeps(coarse.rate_bound(np.array([0.5, -0.2])), 1e-3) == 1
    assert rk4_substeps(coarse.rate_bound(np.array([3.0, 0.0])), 1e-3) == 4  # 165 x 1e-3 / 0.05
    a = b = coarse.initial_state(np.zeros(2), np.array([2.0, -1.0]))
    for k in range(1000):
        u, v = np.array([np.sin(k * 1e-2), 1.0]), np.array([0.3, -0.3])
        a, b = coarse.step(a, u, v), fine.step(b, u, v)
    assert np.allclose(a.xi, b.xi, rtol=0, atol=1e-9) and np.allclose(a.x, b.x, atol=1e-9)
