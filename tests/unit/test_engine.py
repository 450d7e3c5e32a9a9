"""The batched kernels and the reference engine against the per-agent math of the paper's
equations: a row of a batch of many equals the batch of one agent alone (what its node
computes), bit for bit, and both are the equations' products to rounding."""

from __future__ import annotations

import pickle
from dataclasses import fields

import numpy as np
import pytest
import yaml

from binform_agent.batch import ControllerBatch
from binform_agent.controller import AgentController, AgentState, Command
from binform_agent.formation import edge_terms, formation_input, formation_inputs
from binform_common import kernels
from binform_common.inputs import held_signs
from binform_common.kernels import Product, times
from binform_sensor.models import Sensing, sensed
from binform_sensor.quantizer import edge_errors
from binform_sim.run.engine import Engine, controller_groups
from binform_sim.run.reference import run_reference
from binform_sim.scenario import Scenario, parse_scenario
from binform_sim.trajectory import Trajectory
from conftest import PAPER, PAPER_RUNS, ROOT

STEPS = 300


def scenario(name: str, duration: float = STEPS * 1e-3, **changes: object) -> Scenario:
    path = ROOT / "config" / name if "/" in name else PAPER / f"{name}.yaml"
    doc = yaml.safe_load(path.read_text())
    doc["time"] = {**doc.get("time", {}), "dt": 1e-3, "duration": duration}
    doc.update(changes)
    return parse_scenario(doc)


def mixed_team() -> Scenario:
    """Run D with heterogeneous plants: a cubic agent, another linear gain, another c."""
    plant = {
        "model": "linear",
        "a": 30,
        "b": 10,
        "per_agent": {2: {"model": "cubic", "c": 4}, 4: {"a": 20}, 5: {"model": "cubic", "c": 1}},
    }
    return scenario("d_sec5_observer", plant=plant)


def test_a_batch_row_is_the_product_of_its_own_matrix_alone() -> None:
    """kernels.Product: shared and stacked matrices, a zero column skipped, small and large
    batches; each row equals the batch of one, and A x to rounding."""
    rng = np.random.default_rng(4)
    for rows in (1, 5, 40):
        for shared in (True, False):
            one = rng.standard_normal((4, 7))
            mats = [one if shared else rng.standard_normal((4, 7)) for _ in range(rows)]
            for m in mats:
                m[:, 2] = 0.0
            x = rng.standard_normal((rows, 7))
            batch = Product.of(mats)
            out = batch.times(x)
            assert 2 not in batch.picks and batch.shared == (shared or rows == 1)
            for b in range(rows):
                alone = times(Product.of([mats[b]]), x[b])
                assert np.array_equal(out[b], alone) and not np.signbit(out[b] - alone).any()
            again = pickle.loads(pickle.dumps(batch))  # a sweep's worker may get one
            assert np.array_equal(again.times(x), out)
            exact = np.einsum("bij,bj->bi", np.array(mats), x)
            assert np.allclose(out, exact, rtol=0, atol=1e-14)


def test_the_teams_formation_input_is_each_agents_own_sum_exactly() -> None:
    """u^ = -(B (x) I_p) s (eq. b1) as the team's scatter over edges and as each agent's
    sum over its own edges, with signs of -1, 0 and +1: the same bits, the exact integers."""
    s = scenario("a_leader_only")
    engine = Engine(s)
    signs = np.random.default_rng(3).integers(-1, 2, size=(s.m, s.p)).astype(float)
    team = formation_inputs(engine.owner, edge_terms(signs), s.n)
    assert np.array_equal(team, -(s.incidence @ signs))
    for i in range(1, s.n + 1):
        cfg = s.agent_config(i)
        own = formation_input(np.array(cfg.incidence), signs[[k - 1 for k in cfg.edges]])
        assert np.array_equal(own, team[i - 1]) and np.array_equal(
            np.signbit(own), np.signbit(team[i - 1])
        )


@pytest.mark.parametrize("name", PAPER_RUNS)
def test_each_controller_batch_row_is_its_agents_own_controller(name: str) -> None:
    """Random states and inputs: every batch's command and next state equal, row by row,
    the agent's AgentController (its node's math), and the paper's equations to rounding:
    v^r = Gamma^v eta (eq. imv), u = u^ - Gamma^d theta (eq. control.d)."""
    s = scenario(name)
    rng = np.random.default_rng(7)
    configs = [s.agent_config(i) for i in range(1, s.n + 1)]
    for g in controller_groups(configs):
        b = g.batch
        rows = np.arange(s.n)[g.rows]
        z = rng.standard_normal(g.z.shape)
        u_hat, y = rng.standard_normal((len(rows), s.p)), rng.standard_normal((len(rows), s.p))
        u, v_r, d_hat = b.command(z, u_hat)
        after = b.advance(z, y, u_hat, u)
        for row, i in enumerate(rows):
            ctrl = AgentController(configs[i])
            state = AgentState(z[row, : b.q], configs[i].rejection.unpack(z[row, b.q :]))
            alone_u, alone_v, alone_d = b.command(z[row : row + 1], u_hat[row : row + 1])
            assert np.array_equal(alone_u[0], u[row]) and np.array_equal(alone_v[0], v_r[row])
            cmd = Command(u=u[row], v_r=v_r[row], u_hat=u_hat[row], d_hat=None)
            nxt = ctrl.advance(state, y[row], cmd)
            assert nxt.packed is not None and np.array_equal(nxt.packed, after[row])
            gamma = configs[i].velocity.gamma
            assert np.allclose(v_r[row], gamma @ z[row, : b.q], rtol=0, atol=1e-14)
            if d_hat is not None:
                theta = state.rejection["theta"]
                model = configs[i].rejection.model  # type: ignore[union-attr]
                assert np.allclose(d_hat[row], model.gamma @ theta, rtol=0, atol=1e-14)
                assert np.array_equal(u[row], u_hat[row] - d_hat[row])


def per_agent_loop(s: Scenario) -> Trajectory:
    """The closed loop as the nodes compute it: each agent's controller on its own edges'
    signs, each plant alone (batches of one), the sensor's models on every edge."""
    heads = np.array([h - 1 for h, _ in s.edges])
    tails = np.array([t - 1 for _, t in s.edges])
    ctrls = [AgentController(s.agent_config(i)) for i in range(1, s.n + 1)]
    plants = s.plant_config().plants()
    states = [c.initial_state() for c in ctrls]
    ps = [pl.initial_state(s.x0[i], s.xi0[i]) for i, pl in enumerate(plants)]
    sensing = Sensing(s.sensing) if s.sensing is not None else None
    out, held = Trajectory.blank(s, s.steps + 1), None
    for k in range(s.steps + 1):
        x = np.array([p.x for p in ps])
        received = sensed(sensing, edge_errors(x, heads, tails, s.z_star))
        signs = held = held_signs(held, received) if sensing else received
        cmds = [
            c.command(st, signs[[e - 1 for e in c.config.edges]]) for c, st in zip(ctrls, states)
        ]
        out.x[k], out.xi[k], out.signs[k] = x, [p.xi for p in ps], signs
        out.u[k], out.v_r[k] = [c.u for c in cmds], [c.v_r for c in cmds]
        out.u_hat[k] = [c.u_hat for c in cmds]
        for i, (c, st) in enumerate(zip(ctrls, states)):
            for label, value in st.labelled(c.config.is_follower).items():
                getattr(out, label)[k, i, : value.shape[0]] = value
        if k < s.steps:
            states = [c.advance(st, p.xi, cmd) for c, st, p, cmd in zip(ctrls, states, ps, cmds)]
            ps = [pl.step(p, c.u, c.v_r) for pl, p, c in zip(plants, ps, cmds)]
    return out


@pytest.mark.parametrize(
    "make",
    [
        *(lambda name=name: scenario(name) for name in PAPER_RUNS),
        mixed_team,
        lambda: scenario("sensing/mixed.yaml"),
    ],
    ids=[*PAPER_RUNS, "mixed_plants", "sensing_mixed"],
)
@pytest.mark.parametrize("small", [1, kernels.SMALL_BATCH])
def test_the_engine_equals_the_per_agent_loop_bit_for_bit(make, small, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Both ways of computing a product (all terms at once for a small batch, column by
    column for a larger one) meet: with ``small`` = 1 the team's batches go by column and
    each agent alone all at once."""
    monkeypatch.setattr(kernels, "SMALL_BATCH", small)
    s = make()
    team, alone = run_reference(s), per_agent_loop(s)
    for f in ("x", "xi", "signs", "u", "v_r", "u_hat", "eta", "theta", "xi_hat"):
        a, b = getattr(team, f), getattr(alone, f)
        assert np.array_equal(a, b, equal_nan=True), f
        assert np.array_equal(np.signbit(a), np.signbit(b)), f  # even the zeros' signs
    assert {f.name for f in fields(Trajectory)} >= {"x", "theta"}
    assert not np.array_equal(team.x[0], team.x[-1])  # the team moved


def test_agents_are_batched_by_kind() -> None:
    """Run D: the leader (an exosystem copy) and the followers (internal models), two
    batches; the mixed plants of the observer split by plant family too."""
    assert [
        len(np.arange(5)[g.rows])
        for g in controller_groups(
            [scenario("d_sec5_observer").agent_config(i) for i in range(1, 6)]
        )
    ] == [1, 4]
    s = mixed_team()
    kinds = controller_groups([s.agent_config(i) for i in range(1, 6)])
    assert sorted(np.arange(5)[g.rows].tolist() for g in kinds) == [[0], [1, 4], [2, 3]]
    assert all(isinstance(g.batch, ControllerBatch) for g in kinds)


def test_a_bags_reconstructed_v_star_is_the_reference_runs_bit_for_bit() -> None:
    """A harmonic v* (Phi^v a rotation): the bag reader recomputes w^v and v* with the
    stepping the engine uses (exosystem.orbit), so they equal the reference run's."""
    pytest.importorskip("rosbags")  # the bag reader: not in the ROS-free venv of tests/unit
    from binform_sim.bag.decoding import recomputed

    velocity = {
        "known_to": "leader",
        "leader": 1,
        "Phi": [[0, 1.5], [-1.5, 0]],
        "Gamma": {"eye": 2},
        "G": {"eye": 2},
        "w0": [1, 0.5],
        "eta0": 0,
    }
    s = scenario("d_sec5_observer", reference_velocity=velocity)
    reference = run_reference(s)
    rebuilt = recomputed(s, s.steps + 1)
    for f in ("w_v", "v_star"):
        assert np.array_equal(getattr(rebuilt, f), getattr(reference, f)), f
    assert np.ptp(reference.v_star[:, 0]) > 0.1  # v* turns
