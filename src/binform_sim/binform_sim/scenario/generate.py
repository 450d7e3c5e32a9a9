"""Scenarios for large teams: a connected graph, a random formation and z* from it.

:func:`generate` returns a scenario document that :func:`binform_sim.scenario.load_scenario`
accepts; :func:`to_yaml` writes it with a comment block that says how it was made. The
formation is given by positions (so z* lies in range(B^T) by construction), agents start
near their formation slots, and the controller is the one a result of the paper covers:

- no disturbance: the plain controller, Prop. 2 (v* known to the leader) or Prop. 1 (all);
- constant disturbances: the Prop. 3 internal model, Case I (Cor. 1; leader-only only);
- harmonic disturbances: the Sec. 5 observer (any graph; Case II would need a tree).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import yaml

from binform_sim.scenario.graph import Edge
from binform_sim.scenario.numbers import MAX_AGENTS, shown

GRAPHS = ("ring", "grid", "random", "complete")
DISTURBANCES = ("none", "constant", "harmonic")
SPACING = 2.0  # metres between neighbouring formation slots


@dataclass(frozen=True)
class GeneratorOptions:
    agents: int
    dim: int
    graph: str = "ring"
    seed: int = 0
    leader_only: bool = True
    disturbance: str = "none"
    dt: float = 0.001
    duration: float = 10.0

    def problems(self) -> list[str]:
        """Every option that cannot make a valid scenario, with the fix."""
        out = []
        if not 2 <= self.agents <= MAX_AGENTS:  # checked before anything per agent is built
            out.append(
                f"--agents {shown(self.agents)}: give 2 to {MAX_AGENTS}, the team sizes a "
                "scenario may have"
            )
        if self.dim not in (1, 2, 3):
            out.append(f"--dim {self.dim}: give 1, 2 or 3")
        if self.graph not in GRAPHS:
            out.append(f"--graph {self.graph}: use one of {', '.join(GRAPHS)}")
        if self.disturbance not in DISTURBANCES:
            out.append(f"--disturbance {self.disturbance}: use one of {', '.join(DISTURBANCES)}")
        if self.disturbance == "constant" and not self.leader_only:
            out.append(
                "--disturbance constant needs --leader-only: Case I (Cor. 1) relies on "
                "the followers' velocity internal model"
            )
        return out


def ring(n: int) -> list[Edge]:
    return [(i + 1, i) for i in range(1, n)] + ([(1, n)] if n > 2 else [])


def grid(n: int) -> list[Edge]:
    """Agents row by row on a grid of ceil(sqrt(n)) columns, 4-neighbour edges."""
    cols = math.ceil(math.sqrt(n))
    edges = []
    for i in range(n):
        if i % cols:  # agent i + 1 and its left neighbour
            edges.append((i + 1, i))
        if i >= cols:  # and the one above it
            edges.append((i + 1, i + 1 - cols))
    return edges


def complete(n: int) -> list[Edge]:
    return [(head, tail) for head in range(2, n + 1) for tail in range(1, head)]


def random_graph(n: int, rng: np.random.Generator) -> list[Edge]:
    """A random spanning tree (each agent joins an earlier one) plus as many random extra
    edges again: connected, mean degree about 4."""
    edges = [(i, int(rng.integers(1, i))) for i in range(2, n + 1)]
    have = {frozenset(e) for e in edges}
    extra = min(n - 1, n * (n - 1) // 2 - len(edges))
    while extra > 0:
        a, b = (int(v) for v in rng.choice(np.arange(1, n + 1), size=2, replace=False))
        if frozenset((a, b)) not in have:
            have.add(frozenset((a, b)))
            edges.append((max(a, b), min(a, b)))
            extra -= 1
    return edges


def positions(opts: GeneratorOptions, rng: np.random.Generator) -> np.ndarray:
    """Formation slots: the grid itself for a grid graph (a line for p = 1), else random
    points at least SPACING / 2 apart in a cube that gives each agent about SPACING^p of room."""
    n, p = opts.agents, opts.dim
    if opts.graph == "grid":
        cols = math.ceil(math.sqrt(n)) if p > 1 else n
        grid_slots = np.zeros((n, p))
        for i in range(n):
            grid_slots[i, 0] = SPACING * (i % cols)
            if p > 1:
                grid_slots[i, 1] = SPACING * (i // cols)
        return grid_slots
    half = SPACING * (n ** (1.0 / p)) / 2
    slots: list[np.ndarray] = []
    # slots by cell of side SPACING / 2: only a slot in a neighbouring cell can be closer than
    # that, so each point is compared with a few slots, not all (the same decisions)
    cells: dict[tuple[int, ...], list[np.ndarray]] = {}
    around = list(itertools.product((-1, 0, 1), repeat=p))
    while len(slots) < n:
        point = rng.uniform(-half, half, size=p)
        cell = tuple(int(c) for c in np.floor(point / (SPACING / 2)))
        near = (q for d in around for q in cells.get(tuple(c + e for c, e in zip(cell, d)), ()))
        if all(np.linalg.norm(point - q) >= SPACING / 2 for q in near):
            slots.append(point)
            cells.setdefault(cell, []).append(point)
    return np.round(np.array(slots), 3)


def generate(opts: GeneratorOptions) -> dict[str, Any]:
    """The scenario document; ValueError naming every bad option."""
    problems = opts.problems()
    if problems:
        raise ValueError("; ".join(problems))
    rng = np.random.default_rng(opts.seed)
    n, p = opts.agents, opts.dim
    edges = {
        "ring": lambda: ring(n),
        "grid": lambda: grid(n),
        "complete": lambda: complete(n),
        "random": lambda: random_graph(n, rng),
    }[opts.graph]()
    slots = positions(opts, rng)
    start = np.round(slots + rng.uniform(-1.0, 1.0, size=(n, p)), 3)
    w0 = [round(float(v), 3) for v in rng.uniform(-1.0, 1.0, size=p)]
    velocity: dict[str, Any] = {
        "known_to": "leader" if opts.leader_only else "all",
        "Phi": {"zeros": [p, p]},
        "Gamma": {"eye": p},
        "w0": w0,
    }
    if opts.leader_only:
        velocity["leader"] = 1
    doc: dict[str, Any] = {
        "name": f"{opts.graph}_{n}_p{p}_seed{opts.seed}",
        "description": f"Generated: {n} agents in R^{p} on a {opts.graph} graph "
        f"({len(edges)} edges), seed {opts.seed}.",
        "dimension": p,
        "agents": n,
        "graph": {"edges": [list(e) for e in edges]},
        "formation": {"positions": slots.tolist()},
        "initial": {"x": start.tolist(), "xi": 0},
        "plant": {"model": "linear", "a": 1, "b": 1},
        "reference_velocity": velocity,
    }

    def per_agent_w0(size: int) -> dict[int, dict[str, list[float]]]:
        return {
            i: {"w0": [round(float(v), 3) for v in rng.uniform(-0.5, 0.5, size=size)]}
            for i in range(1, n + 1)
        }

    if opts.disturbance == "constant":
        doc["disturbance"] = {
            "Phi": {"zeros": [p, p]},
            "Gamma": {"eye": p},
            "per_agent": per_agent_w0(p),
        }
        doc["controller"] = {"variant": "internal_model"}
    elif opts.disturbance == "harmonic":
        doc["plant"] = {"model": "linear", "a": 30, "b": 10}  # as the paper's Sec. 6 run D
        doc["disturbance"] = {
            "Phi": {"kron": [{"eye": p}, [[0, 1], [-1, 0]]]},
            "Gamma": {"kron": [{"eye": p}, [[0.5, 0.5]]]},
            "per_agent": per_agent_w0(2 * p),
        }
        doc["controller"] = {"variant": "observer", "observer_gain": 50}
    else:
        doc["controller"] = {"variant": "plain"}
    doc["time"] = {"dt": opts.dt, "duration": opts.duration}
    return doc


def command_of(opts: GeneratorOptions) -> str:
    """The command line that makes this scenario again."""
    return (
        f"binform scenario generate --agents {opts.agents} --dim {opts.dim} --graph "
        f"{opts.graph} --seed {opts.seed} {'--leader-only' if opts.leader_only else '--all'}"
        f" --disturbance {opts.disturbance} --dt {opts.dt:g} --duration {opts.duration:g}"
    )


def covered_by(doc: dict[str, Any]) -> str:
    variant = doc["controller"]["variant"]
    if variant == "internal_model":
        return "Prop. 3 internal model, Case I (Cor. 1)"
    if variant == "observer":
        return "the Sec. 5 observer"
    if doc["reference_velocity"]["known_to"] == "leader":
        return "Prop. 2 (v* known to the leader only)"
    return "Prop. 1 (v* known to every agent)"


def to_yaml(doc: dict[str, Any], opts: GeneratorOptions) -> str:
    """The document with a comment block: what made it and what it runs."""
    header = [
        f"# {doc['description']}",
        f"# Made by: {command_of(opts)}",
        f"# Covered by {covered_by(doc)}. z* comes from formation.positions: every cycle closes.",
        "# Validate with `binform validate FILE`; run with `binform run FILE --out DIR`.",
    ]
    body = str(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100))
    return "\n".join(header) + "\n" + body
