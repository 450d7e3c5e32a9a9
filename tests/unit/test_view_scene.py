"""The live view's ROS-free part: the formation scene, its error, and the view's parameters."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from binform_common.parameters import ParameterError
from binform_sensor.quantizer import edge_ends, edge_errors, formation_error, relative_positions
from binform_sim.analysis.metrics import formation_error as metrics_formation_error
from binform_sim.run.plan import step_topics
from binform_sim.scenario import load_scenario
from binform_sim.scenario.graph import desired_positions, incidence_matrix
from binform_sim.view import scene
from binform_sim.view.config import MODULE, from_parameters, view_command, view_parameters

PAPER_A = Path(__file__).resolve().parents[2] / "config" / "paper" / "a_leader_only.yaml"


@pytest.fixture(scope="module")
def paper_a():
    return load_scenario(PAPER_A)


def test_edge_errors_are_b_transpose_kron_i_x_minus_z_star(paper_a) -> None:
    s = paper_a
    rng = np.random.default_rng(1)
    x = rng.normal(size=(s.n, s.p))
    b = incidence_matrix(s.n, s.edges)
    expected = (np.kron(b.T, np.eye(s.p)) @ x.ravel()).reshape(s.m, s.p) - s.z_star
    np.testing.assert_allclose(edge_errors(x, s.heads, s.tails, s.z_star), expected, atol=1e-12)
    doubled = (np.kron(b.T, np.eye(s.p)) @ (2 * x).ravel()).reshape(s.m, s.p) - s.z_star
    run = np.stack([x, 2 * x])  # a run's samples (K+1, N, p) at once: the same per sample
    np.testing.assert_allclose(
        edge_errors(run, s.heads, s.tails, s.z_star), np.stack([expected, doubled]), atol=1e-12
    )


def test_the_formation_error_is_the_largest_edge_error_and_the_analysis_one(paper_a) -> None:
    s = paper_a
    x = np.random.default_rng(2).normal(size=(s.n, s.p))
    z_tilde = edge_errors(x, s.heads, s.tails, s.z_star)
    largest = max(float(np.linalg.norm(z)) for z in z_tilde)
    assert float(formation_error(z_tilde)) == pytest.approx(largest, rel=1e-12)
    np.testing.assert_allclose(
        formation_error(np.stack([z_tilde, 2 * z_tilde])), [largest, 2 * largest], rtol=1e-12
    )
    assert float(formation_error(np.zeros((0, 2)))) == 0.0
    assert metrics_formation_error is formation_error  # the analysis's e(t) and the view's e


def test_desired_shape_realizes_z_star_with_its_centroid_at_the_origin(paper_a) -> None:
    s = paper_a
    shape = desired_positions(s.n, s.edges, s.z_star)
    np.testing.assert_allclose(relative_positions(shape, s.heads, s.tails), s.z_star, atol=1e-12)
    np.testing.assert_allclose(shape.mean(axis=0), 0.0, atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(
    st.integers(2, 7),
    st.integers(1, 3),
    st.integers(0, 2**31 - 1),
)
def test_the_ghost_sits_at_the_centroid_and_has_no_formation_error(
    n: int, p: int, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    edges = [(i + 1, int(rng.integers(1, i + 1))) for i in range(1, n)]  # a random tree
    x_star = rng.normal(size=(n, p))
    heads, tails = edge_ends([h for h, _ in edges], [t for _, t in edges])
    z_star = relative_positions(x_star, heads, tails)  # feasible by construction
    x = rng.normal(size=(n, p)) * 5
    ghost = scene.ghost_positions(x, desired_positions(n, edges, z_star))
    np.testing.assert_allclose(ghost.mean(axis=0), x.mean(axis=0), atol=1e-9)
    assert formation_error(edge_errors(ghost, heads, tails, z_star)) < 1e-9
    assert formation_error(edge_errors(x_star, heads, tails, z_star)) < 1e-12


def test_the_scene_has_a_sphere_per_agent_and_ghost_and_three_lines_per_edge(paper_a) -> None:
    s = paper_a
    x = np.arange(s.n * s.p, dtype=float).reshape(s.n, s.p)
    signs = np.ones((s.m, s.p))
    shape = desired_positions(s.n, s.edges, s.z_star)
    view = scene.formation_scene(x, s.heads, s.tails, signs, shape)
    ids = [sp.id for sp in view.spheres]
    assert ids == [f"agent_{i}" for i in range(1, 6)] + [f"ghost_{i}" for i in range(1, 6)]
    assert [sp.center[:2] for sp in view.spheres[:5]] == [tuple(r) for r in x]
    assert all(sp.center[2] == 0.0 for sp in view.spheres)  # p = 2 padded with z = 0
    assert len(view.lines) == 3 * s.m
    assert {sp.color for sp in view.spheres[5:]} == {scene.GHOST}


def test_each_axis_leg_of_an_edge_shows_that_axis_sign() -> None:
    x = np.array([[0.0, 0.0], [2.0, 1.0]])
    heads, tails = edge_ends([2], [1])  # z_1 = x_2 - x_1 = (2, 1)
    signs = np.array([[1.0, -1.0]])  # too far along x, too close along y
    view = scene.formation_scene(x, heads, tails, signs, np.zeros((2, 2)))
    legs = next(line for line in view.lines if line.id == "edge_1_sign")
    assert legs.points == ((0.0, 0.0, 0.0), (2.0, 0.0, 0.0), (2.0, 1.0, 0.0))
    assert legs.colors == (scene.TOO_LARGE, scene.TOO_SMALL)
    unknown = scene.formation_scene(x, heads, tails, None, np.zeros((2, 2)))
    legs = next(line for line in unknown.lines if line.id == "edge_1_sign")
    assert legs.colors == (scene.UNKNOWN, scene.UNKNOWN)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3), st.integers(1, 3))
def test_axis_legs_move_one_axis_at_a_time_from_tail_to_head(v: list[float], p: int) -> None:
    tail, head = np.zeros(p), np.array(v[:p])
    points = np.array(scene.axis_legs(tail, head))
    assert points.shape == (p + 1, 3)
    np.testing.assert_array_equal(points[0], scene.point3(tail))
    np.testing.assert_array_equal(points[-1], scene.point3(head))
    steps = np.diff(points, axis=0)
    for a in range(p):
        assert np.count_nonzero(np.delete(steps[a], a)) == 0  # leg a moves along axis a only


def test_view_parameters_round_trip_and_name_what_the_scene_needs(paper_a) -> None:
    s = paper_a
    params = view_parameters(s, step_topics(s), port=9000, display_rate_hz=10)
    cfg = from_parameters(params)
    assert (cfg.port, cfg.host, cfg.display_rate_hz) == (9000, "127.0.0.1", 10.0)
    assert list(zip(cfg.topics, cfg.types)) == step_topics(s)
    assert cfg.edges == s.edges and cfg.n == s.n and not cfg.wait_for_start
    np.testing.assert_array_equal(cfg.z_star, s.z_star)
    assert from_parameters(view_parameters(s, [], wait_for_start=True)).wait_for_start


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"port": 70000}, "'port'"),
        ({"port": True}, "'port'"),
        ({"display_rate_hz": 0.0}, "'display_rate_hz'"),
        ({"types": ["std_msgs/msg/String"]}, "'topics'"),
        ({"heads": [1]}, "'heads'"),
        ({"tails": [9, 1, 2, 3, 3, 4]}, "agent 9"),
    ],
)
def test_bad_view_parameters_are_refused_by_name(paper_a, change: dict, named: str) -> None:
    params = {**view_parameters(paper_a, step_topics(paper_a)), **change}
    with pytest.raises(ParameterError, match=named):
        from_parameters(params)
    missing = view_parameters(paper_a, step_topics(paper_a))
    del missing["agents"]
    with pytest.raises(ParameterError, match="'agents' is missing"):
        from_parameters(missing)


def test_the_view_command_runs_the_view_module_with_its_parameters_file() -> None:
    command = view_command(Path("/tmp/run/params/view.yaml"))
    assert command[1:3] == ["-m", MODULE]
    assert command[-2:] == ["--params-file", "/tmp/run/params/view.yaml"]


def test_the_cli_default_port_is_the_views() -> None:
    from binform_sim.cli import DEFAULT_VIEW_PORT
    from binform_sim.view.config import DEFAULT_PORT

    assert DEFAULT_VIEW_PORT == DEFAULT_PORT
