import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from binform_sim.scenario.graph import (
    components,
    edges_from_incidence,
    formation_from_offsets,
    fundamental_cycles,
    incidence_matrix,
    is_tree,
    open_edges,
    short_cycles,
)

PAPER_EDGES = [(2, 1), (3, 2), (4, 2), (4, 3), (5, 3), (5, 4)]
PAPER_B = np.array(
    [
        [-1, 0, 0, 0, 0, 0],
        [+1, -1, -1, 0, 0, 0],
        [0, +1, 0, -1, -1, 0],
        [0, 0, +1, +1, 0, -1],
        [0, 0, 0, 0, +1, +1],
    ],
    dtype=float,
)


def test_paper_incidence_matrix_round_trips():
    assert np.array_equal(incidence_matrix(5, PAPER_EDGES), PAPER_B)
    assert edges_from_incidence(PAPER_B) == PAPER_EDGES


def test_relative_positions_are_b_transpose_x():
    x = np.random.default_rng(0).normal(size=(5, 2))
    z = formation_from_offsets(PAPER_EDGES, x)
    assert np.allclose(z, PAPER_B.T @ x)


def test_printed_tree_is_not_a_tree_and_the_fixed_one_is():
    printed = PAPER_EDGES[:4]  # "removing the two last columns of B"
    assert not is_tree(5, printed)
    assert components(5, printed) == [[1, 2, 3, 4], [5]]
    assert is_tree(5, [PAPER_EDGES[k - 1] for k in (1, 2, 3, 5)])


def test_short_cycles_of_the_paper_graph():
    names = sorted(c.describe().split(" ")[1] for c in short_cycles(5, PAPER_EDGES))
    assert names == ["2-3-4", "3-5-4"]
    assert len(fundamental_cycles(5, PAPER_EDGES)) == 6 - 5 + 1


@st.composite
def connected_graphs(draw):
    n = draw(st.integers(2, 9))
    edges = []
    for node in range(2, n + 1):  # a random spanning tree, random orientation
        other = draw(st.integers(1, node - 1))
        edges.append((node, other) if draw(st.booleans()) else (other, node))
    extra = draw(st.lists(st.tuples(st.integers(1, n), st.integers(1, n)), max_size=8))
    for a, b in extra:
        if a != b and (a, b) not in edges and (b, a) not in edges:
            edges.append((a, b))
    return n, edges


@settings(max_examples=60, deadline=None)
@given(connected_graphs(), st.integers(0, 2**32 - 1))
def test_cycles_close_for_every_realisable_formation(graph, seed):
    n, edges = graph
    z_star = formation_from_offsets(edges, np.random.default_rng(seed).normal(size=(n, 2)))
    basis = fundamental_cycles(n, edges)
    assert len(basis) == len(edges) - n + 1
    for cycle in basis + short_cycles(n, edges):
        assert np.allclose(cycle.closure(z_star), 0, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(connected_graphs(), st.integers(0, 2**32 - 1), st.integers(0, 40))
def test_the_linear_feasibility_check_agrees_with_the_cycle_basis(graph, seed, moved):
    """open_edges (a spanning tree's positions, O(N + M)) finds an open cycle exactly when
    the cycle basis does: none for a realisable z*, and some once one edge's z* moves."""
    n, edges = graph
    z_star = formation_from_offsets(edges, np.random.default_rng(seed).normal(size=(n, 2)))
    assert open_edges(n, edges, z_star, 1e-9) == []
    z_star[moved % len(edges)] += [0.5, 0.0]
    basis_open = [c for c in fundamental_cycles(n, edges) if np.abs(c.closure(z_star)).max() > 1e-9]
    assert bool(open_edges(n, edges, z_star, 1e-9)) == bool(basis_open)


def test_the_printed_z4_opens_the_cycles_through_edge_4():
    """Erratum 1: with the printed z4* = [1, sqrt3] edge 4, outside the BFS tree from agent 1
    (edges 1, 2, 3, 5), does not close its cycle; with [1, -sqrt3] every edge does."""
    s3 = np.sqrt(3.0)
    z = np.array([[0, 2], [1, s3], [2, 0], [1, -s3], [1, -2 - s3], [0, -2]], dtype=float)
    assert open_edges(5, PAPER_EDGES, z, 1e-9) == []
    z[3] = [1, s3]
    assert open_edges(5, PAPER_EDGES, z, 1e-9) == [3]
