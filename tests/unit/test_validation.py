"""Validation refuses, with the field and a fix, what the paper's results do not cover."""

import copy
import subprocess
import sys

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from binform_sim.scenario import ScenarioError, load_scenario, parse_scenario
from binform_sim.scenario.graph import formation_from_offsets
from support import PAPER, PAPER_RUNS


def paper(name: str) -> dict:
    return yaml.safe_load((PAPER / f"{name}.yaml").read_text())


def problems_of(doc: dict) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc, "test.yaml")
    return [str(p) for p in info.value.problems]


@pytest.mark.parametrize("name", PAPER_RUNS)
def test_paper_runs_are_valid(name):
    s = load_scenario(PAPER / f"{name}.yaml")
    assert s.n == 5 and s.p == 2 and s.steps == 30000


def test_printed_z_star_is_refused_naming_both_open_cycles():
    with pytest.raises(ScenarioError) as info:
        load_scenario(PAPER / "printed_z_star.yaml")
    text = str(info.value)
    assert "formation.z_star" in text and "range(B^T)" in text
    assert "cycle 2-3-4" in text and "cycle 3-5-4" in text
    assert "3.4641" in text  # 2 sqrt(3): how far each cycle misses


def test_corrected_z_star_matches_the_guides_shape():
    s = load_scenario(PAPER / "a_leader_only.yaml")
    shape = np.array([[0, 0], [0, 2], [1, 2 + np.sqrt(3)], [2, 2], [2, 0]])
    assert np.allclose(s.z_star, formation_from_offsets(s.edges, shape))
    # Edge 5 = (3,5) is a diagonal of the pentagon (length 2 + ... = 3.86), not a side:
    # the other five edges have length 2.
    lengths = np.linalg.norm(s.z_star, axis=1)
    assert np.allclose(np.delete(lengths, 4), 2.0) and lengths[4] > 3.8


def test_disconnected_graph_is_refused():
    doc = paper("c_case2_harmonic_tree")
    doc["graph"]["edges"] = [[2, 1], [3, 2], [4, 2], [4, 3]]  # the printed "tree"
    (text,) = [p for p in problems_of(doc) if p.startswith("graph")]
    assert "not connected" in text and "{5}" in text


def test_case_ii_without_a_tree_is_refused():
    doc = paper("c_case2_harmonic_tree")
    doc["graph"]["edges"] = paper("a_leader_only")["graph"]["edges"]
    doc["formation"] = paper("a_leader_only")["formation"]
    text = " ".join(problems_of(doc))
    assert "controller.variant" in text and "not a tree" in text and "Case II" in text


def test_non_skew_phi_is_refused():
    doc = paper("c_case2_harmonic_tree")
    doc["disturbance"]["per_agent"][2]["Phi"] = [
        [0, 1, 0, 0],
        [1, 0, 0, 0],
        [0, 0, 0, 1],
        [0, 0, -1, 0],
    ]
    text = " ".join(problems_of(doc))
    assert "disturbance (agent 2).Phi: is not skew-symmetric" in text


def test_unobservable_pair_is_refused():
    doc = paper("d_sec5_observer")
    doc["disturbance"]["Gamma"] = [[0.5, 0, 0, 0, 0, 0], [0, 0, 0, 0.5, 0, 0]]
    text = " ".join(problems_of(doc))
    assert "(Gamma^d, Phi^d) is not observable (rank 2 < 6)" in text


def test_g_must_equal_gamma_transpose_for_prop_2():
    doc = paper("a_leader_only")
    doc["reference_velocity"]["G"] = [[2, 0], [0, 1]]
    assert any(p.startswith("reference_velocity.G: differs from Gamma^T") for p in problems_of(doc))


def test_leader_only_without_leader_is_refused():
    doc = paper("a_leader_only")
    del doc["reference_velocity"]["leader"]
    assert any(p.startswith("reference_velocity.leader: is missing") for p in problems_of(doc))


def test_wrong_shapes_and_unknown_fields_are_all_listed_at_once():
    doc = paper("a_leader_only")
    doc["initial"]["x"] = [[0, 0]] * 4
    doc["formation"]["z_star"] = [[0, 2]] * 5
    doc["plant"]["gain"] = 3
    problems = problems_of(doc)
    assert any(p.startswith("initial.x: expected a 5x2 matrix") for p in problems)
    assert any(p.startswith("formation.z_star: expected a 6x2 matrix") for p in problems)
    assert any(p.startswith("plant.gain: is not a known field") for p in problems)


def test_edge_naming_a_missing_agent_is_refused():
    doc = paper("a_leader_only")
    doc["graph"]["edges"][5] = [6, 4]
    assert any("graph.edges[6]: names agent 6" in p for p in problems_of(doc))


def test_case_i_with_v_star_known_to_all_is_refused():
    doc = paper("b_case1_constant_disturbance")
    doc["reference_velocity"]["known_to"] = "all"
    doc["reference_velocity"].pop("leader", None)
    text = " ".join(problems_of(doc))
    assert "controller.variant" in text and "Case I needs v* known to the leader only" in text
    doc["validation"] = {"require_guarantee": False}
    assert parse_scenario(doc).known_to == "all"


def test_plain_controller_with_disturbance_needs_opt_in():
    doc = paper("b_case1_constant_disturbance")
    doc["controller"]["variant"] = "plain"
    assert any("controller.variant: is plain" in p for p in problems_of(doc))
    doc["validation"] = {"require_guarantee": False}
    assert parse_scenario(doc).variant == "plain"


def test_malformed_yaml_is_refused_with_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("agents: 5\ngraph: {edges: [[2, 1]\n")
    with pytest.raises(ScenarioError, match=r"line \d+, column \d+: is not valid YAML"):
        load_scenario(bad)


def test_cli_validate_exit_codes(tmp_path):
    good = subprocess.run(
        [sys.executable, "-m", "binform_sim.cli", "validate", str(PAPER / "a_leader_only.yaml")],
        capture_output=True,
        text=True,
    )
    assert good.returncode == 0 and good.stdout.startswith("ok:")
    bad = subprocess.run(
        [sys.executable, "-m", "binform_sim.cli", "validate", str(PAPER / "printed_z_star.yaml")],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "cycle 2-3-4" in bad.stderr
    missing = subprocess.run(
        [sys.executable, "-m", "binform_sim.cli", "validate", str(tmp_path / "none.yaml")],
        capture_output=True,
        text=True,
    )
    assert missing.returncode == 2 and "does not exist" in missing.stderr


def _random_graph_doc(n, edges, z_star):
    doc = copy.deepcopy(paper("a_leader_only"))
    doc["agents"] = n
    doc["graph"] = {"edges": [list(e) for e in edges]}
    doc["formation"] = {"z_star": z_star.tolist()}
    doc["initial"] = {"x": np.zeros((n, 2)).tolist()}
    return doc


@st.composite
def random_formations(draw):
    n = draw(st.integers(3, 8))
    edges = [(node, draw(st.integers(1, node - 1))) for node in range(2, n + 1)]
    for a, b in draw(
        st.lists(st.tuples(st.integers(1, n), st.integers(1, n)), min_size=1, max_size=6)
    ):
        if a != b and (a, b) not in edges and (b, a) not in edges:
            edges.append((a, b))
    seed = draw(st.integers(0, 2**32 - 1))
    return n, edges, np.random.default_rng(seed)


@settings(max_examples=40, deadline=None)
@given(random_formations())
def test_realisable_z_star_always_passes(case):
    n, edges, rng = case
    z_star = formation_from_offsets(edges, rng.uniform(-5, 5, size=(n, 2)))
    assert parse_scenario(_random_graph_doc(n, edges, z_star)).m == len(edges)


@settings(max_examples=40, deadline=None)
@given(random_formations())
def test_perturbation_off_the_range_always_fails(case):
    n, edges, rng = case
    if len(edges) == n - 1:  # a tree: every z* is realisable
        edges.append(
            next(
                (a, b)
                for a in range(1, n + 1)
                for b in range(1, n + 1)
                if a != b and (a, b) not in edges and (b, a) not in edges
            )
        )
    z_star = formation_from_offsets(edges, rng.uniform(-5, 5, size=(n, 2)))
    # Project a random direction onto the orthogonal complement of range(B^T): the cycle space.
    from binform_sim.scenario.graph import incidence_matrix

    b = incidence_matrix(n, edges)
    direction = rng.normal(size=(len(edges), 2))
    direction -= b.T @ np.linalg.lstsq(b.T, direction, rcond=None)[0]
    direction /= np.abs(direction).max()
    problems = problems_of(_random_graph_doc(n, edges, z_star + 0.01 * direction))
    assert problems and all("formation.z_star: is not in range(B^T)" in p for p in problems)


def test_the_domain_probes_report_is_found_whatever_follows_it():
    from binform_sim.run.preflight import last_report

    report = '{"nodes": ["/intruder"], "publishers": {"/edge_1/sign": ["/intruder"]}}'
    teardown_dump = "Fatal Python error: Aborted\n\nThread 0x7f (most recent call first):\n"
    assert last_report(f"{report}\n{teardown_dump}") == {
        "nodes": ["/intruder"],
        "publishers": {"/edge_1/sign": ["/intruder"]},
    }
    assert last_report(teardown_dump) is None
    assert last_report('"a string"\n[1, 2]\n{"nodes": []}') is None
