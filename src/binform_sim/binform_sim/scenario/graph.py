"""Formation graphs: incidence matrix, connectivity, cycles and the feasibility of z*.

Edges are given as (head, tail) with 1-based agent numbers as in the paper; B[head, k] = +1,
B[tail, k] = -1, so that z_k = x_head - x_tail and z = (B^T (x) I_p) x  (eq. a8).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from binform_sensor.quantizer import edge_ends, relative_positions

Array = NDArray[np.float64]
Edge = tuple[int, int]


def incidence_matrix(n_agents: int, edges: list[Edge]) -> Array:
    """B (N, M) from 1-based (head, tail) pairs."""
    b = np.zeros((n_agents, len(edges)))
    for k, (head, tail) in enumerate(edges):
        b[head - 1, k] = 1.0
        b[tail - 1, k] = -1.0
    return b


def desired_positions(n_agents: int, edges: Sequence[Edge], z_star: Array) -> Array:
    """Positions x* (N, p) with B^T x* = z* and centroid 0.

    For a feasible z* (in range(B^T), which validation checks) on a connected graph the
    solutions differ by a common translation (null(B^T) = span(1)); the least-norm one is
    orthogonal to 1 in every axis, i.e. has its centroid at the origin."""
    b = incidence_matrix(n_agents, list(edges))
    solution, *_ = np.linalg.lstsq(b.T, np.asarray(z_star, dtype=float), rcond=None)
    return np.asarray(solution - solution.mean(axis=0), dtype=float)


def edges_from_incidence(b: Array) -> list[Edge]:
    """The inverse of :func:`incidence_matrix`; ValueError on a column that is not an edge."""
    edges = []
    for k in range(b.shape[1]):
        column = b[:, k]
        heads, tails = np.flatnonzero(column == 1.0), np.flatnonzero(column == -1.0)
        if len(heads) != 1 or len(tails) != 1 or np.count_nonzero(column) != 2:
            raise ValueError(f"column {k + 1} must hold exactly one +1 and one -1")
        edges.append((int(heads[0]) + 1, int(tails[0]) + 1))
    return edges


def components(n_agents: int, edges: list[Edge]) -> list[list[int]]:
    """Connected components as sorted lists of 1-based agents."""
    neighbours: dict[int, set[int]] = {i: set() for i in range(1, n_agents + 1)}
    for head, tail in edges:
        neighbours[head].add(tail)
        neighbours[tail].add(head)
    seen: set[int] = set()
    result = []
    for start in range(1, n_agents + 1):
        if start in seen:
            continue
        queue, part = deque([start]), []
        seen.add(start)
        while queue:
            node = queue.popleft()
            part.append(node)
            for nxt in sorted(neighbours[node] - seen):
                seen.add(nxt)
                queue.append(nxt)
        result.append(sorted(part))
    return result


def is_tree(n_agents: int, edges: list[Edge]) -> bool:
    """Connected and acyclic: N - 1 edges that join every agent."""
    return len(edges) == n_agents - 1 and len(components(n_agents, edges)) == 1


@dataclass(frozen=True)
class Cycle:
    """A fundamental cycle: its agents in order and its edges with the direction travelled."""

    agents: tuple[int, ...]
    edges: tuple[tuple[int, int], ...]  # (1-based edge number, +1 along / -1 against)

    def closure(self, z_star: Array) -> Array:
        """Signed sum of z* around the cycle; zero iff the cycle closes."""
        return sum((sign * z_star[k - 1] for k, sign in self.edges), np.zeros(z_star.shape[1]))

    def describe(self) -> str:
        start = self.agents.index(min(self.agents))
        path = "-".join(str(a) for a in self.agents[start:] + self.agents[:start])
        terms = " ".join(f"{'+' if s > 0 else '-'} z{k}*" for k, s in self.edges).lstrip("+ ")
        return f"cycle {path} ({terms})"


def _adjacency(n_agents: int, edges: list[Edge]) -> dict[int, list[tuple[int, int]]]:
    adjacency: dict[int, list[tuple[int, int]]] = {i: [] for i in range(1, n_agents + 1)}
    for k, (head, tail) in enumerate(edges):
        adjacency[head].append((tail, k))
        adjacency[tail].append((head, k))
    return adjacency


def _shortest_path(
    adjacency: dict[int, list[tuple[int, int]]], src: int, dst: int, allowed: set[int]
) -> list[tuple[int, int]] | None:
    """BFS path src -> dst using only ``allowed`` edges, as (node left, 0-based edge) steps."""
    previous: dict[int, tuple[int, int] | None] = {src: None}
    queue = deque([src])
    while queue and dst not in previous:
        node = queue.popleft()
        for nxt, k in adjacency[node]:
            if k in allowed and nxt not in previous:
                previous[nxt] = (node, k)
                queue.append(nxt)
    if dst not in previous:
        return None
    steps, node = [], dst
    while previous[node] is not None:
        before, k = previous[node]  # type: ignore[misc]
        steps.append((before, k))
        node = before
    return steps[::-1]


def _cycle_through(edges: list[Edge], k: int, path: list[tuple[int, int]]) -> Cycle:
    """The cycle head(k) -> ... -> tail(k) along ``path``, closed by edge k back to the head."""
    head, tail = edges[k]

    def along(edge: int, src: int) -> int:  # +1 travelling tail -> head
        return 1 if edges[edge][1] == src else -1

    agents = [head] + [edges[e][0] if edges[e][1] == src else edges[e][1] for src, e in path]
    steps = [(e + 1, along(e, src)) for src, e in path] + [(k + 1, along(k, tail))]
    return Cycle(agents=tuple(agents), edges=tuple(steps))


def fundamental_cycles(n_agents: int, edges: list[Edge]) -> list[Cycle]:
    """A cycle basis of a connected graph: one cycle per edge outside a BFS spanning tree."""
    adjacency = _adjacency(n_agents, edges)
    tree: set[int] = set()
    reached, queue = {1}, deque([1])
    while queue:
        node = queue.popleft()
        for nxt, k in adjacency[node]:
            if nxt not in reached:
                reached.add(nxt)
                tree.add(k)
                queue.append(nxt)
    cycles = []
    for k, (head, tail) in enumerate(edges):
        if k not in tree:
            path = _shortest_path(adjacency, head, tail, tree)
            assert path is not None, "fundamental cycles need a connected graph"
            cycles.append(_cycle_through(edges, k, path))
    return cycles


def spanning_tree(n_agents: int, edges: list[Edge]) -> dict[int, tuple[int, int]]:
    """A BFS spanning tree from agent 1 in O(N + M): each reached agent's (parent, 0-based
    edge to it); the root's is (0, -1)."""
    adjacency = _adjacency(n_agents, edges)
    parent: dict[int, tuple[int, int]] = {1: (0, -1)}
    queue = deque([1])
    while queue:
        node = queue.popleft()
        for nxt, k in adjacency[node]:
            if nxt not in parent:
                parent[nxt] = (node, k)
                queue.append(nxt)
    return parent


def open_edges(n_agents: int, edges: list[Edge], z_star: Array, scale: float) -> list[int]:
    """The 0-based edges outside a BFS spanning tree whose fundamental cycle does not close
    (z* in range(B^T) iff there are none), in O(N + M): the tree's edges fix positions x*
    (x*_1 = 0, x*_head - x*_tail = z*_k along the tree), and each other edge k must agree,
    |x*_head - x*_tail - z*_k| <= ``scale`` on every axis. A connected graph only."""
    parent = spanning_tree(n_agents, edges)
    z = np.asarray(z_star, dtype=float)
    x = np.zeros((n_agents + 1, z.shape[1]))
    for agent in parent:  # in BFS order (a dict keeps its insertion order): parents first
        above, k = parent[agent]
        if k < 0:
            continue
        head, _ = edges[k]
        x[agent] = x[above] + z[k] if head == agent else x[above] - z[k]
    tree = {k for _, k in parent.values()}
    heads = np.array([h for h, _ in edges])
    tails = np.array([t for _, t in edges])
    residual = np.abs(x[heads] - x[tails] - z).max(axis=1, initial=0.0)
    return [k for k in np.flatnonzero(residual > scale).tolist() if k not in tree]


def short_cycles(n_agents: int, edges: list[Edge]) -> list[Cycle]:
    """For every edge the shortest cycle through it (distinct edge sets, shortest first):
    the cycles a person draws when checking a formation by hand."""
    adjacency = _adjacency(n_agents, edges)
    found: dict[frozenset[int], Cycle] = {}
    for k, (head, tail) in enumerate(edges):
        path = _shortest_path(adjacency, head, tail, set(range(len(edges))) - {k})
        if path is not None:
            cycle = _cycle_through(edges, k, path)
            found.setdefault(frozenset(e for e, _ in cycle.edges), cycle)
    return sorted(found.values(), key=lambda c: (len(c.edges), sorted(c.agents)))


def formation_from_offsets(edges: list[Edge], x_star: Array) -> Array:
    """z* (M, p) of a formation given by positions x* (N, p): z*_k = x*_head - x*_tail."""
    heads, tails = edge_ends([h for h, _ in edges], [t for _, t in edges])
    return relative_positions(np.asarray(x_star, dtype=float), heads, tails)
