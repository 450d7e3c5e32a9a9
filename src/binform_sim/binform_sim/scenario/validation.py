"""What the paper's results need of a scenario, checked before anything starts.

- the graph is connected (Sec. 2) and z* lies in range(B^T (x) I_p) (eq. a8): every cycle closes;
- Phi and every Phi^d_i are skew-symmetric (eq. Phi, Prop. 3);
- a follower internal model needs (Gamma^v, Phi) observable and G = Gamma^v^T (Prop. 2);
- the Prop. 3 internal model needs G^d_i = Gamma^d_i^T (eq. choice.d);
- the Sec. 5 observer needs (Gamma^d_i, Phi^d_i) observable and a Hurwitz error system
  (eq. est.err.var);
- some result of the paper covers the scenario (:mod:`binform_sim.scenario.paper_results`
  decides which: for the internal model, Case I of Cor. 1 or Case II of Cor. 2).

With ``validation.require_guarantee: false`` a run outside these results is allowed (for
experiments); the structural checks (shapes, connectivity, feasibility) always apply.
"""

from __future__ import annotations

import numpy as np

from binform_agent.rejection import ObserverRejection
from binform_common.discretize import Array
from binform_sim.scenario.graph import (
    Cycle,
    components,
    fundamental_cycles,
    open_edges,
    short_cycles,
)
from binform_sim.scenario.horizon import horizon_problems
from binform_sim.scenario.model import Problem, Scenario
from binform_sim.scenario.paper_results import TOLERANCE, covering


def skew_defect(a: Array) -> float:
    """max |A + A^T| (inf if it overflows)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return float(np.max(np.abs(a + a.T), initial=0.0))


def is_skew(a: Array) -> bool:
    return skew_defect(a) <= TOLERANCE * max(1.0, float(np.abs(a).max(initial=0.0)))


def observability_rank(c: Array, a: Array) -> int:
    """Rank of [C; CA; ...; CA^{n-1}]; ValueError if its entries overflow."""
    n = a.shape[0]
    blocks, block = [], c
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(n):
            blocks.append(block)
            block = block @ a
    stacked = np.vstack(blocks) if n else np.zeros((0, 0))
    if not np.isfinite(stacked).all():
        raise ValueError("[C; CA; ...] overflows: its entries are too large to analyse")
    return int(np.linalg.matrix_rank(stacked, tol=1e-9)) if n else 0


def validate(s: Scenario) -> list[Problem]:
    """Every reason the scenario must not run (empty when it may)."""
    problems = _graph_problems(s)
    problems += _overflow_problems(s)
    problems += horizon_problems(s) if not problems else []
    problems += _velocity_problems(s)
    problems += _disturbance_problems(s)
    if s.require_guarantee:
        problems += _guarantee_problems(s)
    return problems


def _overflow_problems(s: Scenario) -> list[Problem]:
    """Exosystem outputs at t = 0 (v*(0) = Gamma w(0), d_i(0) = Gamma^d w^d(0)) that are
    not finite numbers: a run would end at its first step with a non-finite command."""
    exosystems = [("reference_velocity", s.velocity)] + [
        (f"disturbance (agent {i})", d.exosystem)
        for i, d in enumerate(s.disturbances, start=1)
        if d is not None
    ]
    problems = []
    for where, e in exosystems:
        with np.errstate(over="ignore", invalid="ignore"):
            output = e.gamma @ e.w0
        if not np.isfinite(output).all():
            problems.append(
                Problem(
                    f"{where}.w0",
                    "gives an output Gamma w0 at t = 0 that is not a finite number.",
                    "scale w0 (or Gamma) down",
                )
            )
    return problems


def _graph_problems(s: Scenario) -> list[Problem]:
    if not s.edges:
        return []
    parts = components(s.n, s.edges)
    if len(parts) > 1:
        listed = "; ".join("{" + ", ".join(map(str, part)) + "}" for part in parts)
        return [
            Problem(
                "graph",
                f"is not connected: {len(parts)} components {listed}.",
                "add edges that join the components (the paper needs a connected graph)",
            )
        ]
    scale = TOLERANCE * max(1.0, float(np.abs(s.z_star).max()))
    if not open_edges(s.n, s.edges, s.z_star, scale):  # O(N + M); the cycles below name why
        return []

    def is_open(cycle: Cycle) -> bool:
        return float(np.max(np.abs(cycle.closure(s.z_star)))) > scale

    # The short cycles name what a person would check; the basis makes the test complete.
    open_cycles = [c for c in short_cycles(s.n, s.edges) if is_open(c)] or [
        c for c in fundamental_cycles(s.n, s.edges) if is_open(c)
    ]
    return [
        Problem(
            "formation.z_star",
            f"is not in range(B^T): {cycle.describe()} does not close, the sum is "
            f"[{', '.join(f'{g:.6g}' for g in cycle.closure(s.z_star))}] instead of 0.",
            "choose z* as differences of one set of positions (formation.positions "
            "does that for you); check the sign of each edge's entries around this "
            "cycle",
        )
        for cycle in open_cycles
    ]


def _velocity_problems(s: Scenario) -> list[Problem]:
    problems = []
    v = s.velocity
    if not is_skew(v.phi):
        problems.append(
            Problem(
                "reference_velocity.Phi",
                f"is not skew-symmetric (max |Phi + Phi^T| = {skew_defect(v.phi):.3g}).",
                "use Phi with Phi^T = -Phi (eq. Phi of Prop. 2)",
            )
        )
    if s.known_to == "leader":
        if s.leader is None:
            problems.append(
                Problem(
                    "reference_velocity.leader",
                    "is missing: v* is known to the leader only, but no leader is named.",
                    "set leader: <agent number>, or known_to: all",
                )
            )
        if observability_rank(v.gamma, v.phi) < v.phi.shape[0]:
            problems.append(
                Problem(
                    "reference_velocity",
                    "(Gamma, Phi) is not observable "
                    f"(rank {observability_rank(v.gamma, v.phi)} < "
                    f"{v.phi.shape[0]}); followers cannot recover v*.",
                    "choose Gamma so that (Gamma, Phi) is observable (Prop. 2)",
                )
            )
        if not np.allclose(s.follower_g, v.gamma.T, atol=TOLERANCE):
            problems.append(
                Problem(
                    "reference_velocity.G",
                    "differs from Gamma^T; Prop. 2 needs G = Gamma^v^T (eq. breve.G).",
                    "remove G (it defaults to Gamma^T) or set it to Gamma^T",
                )
            )
    return problems


def _disturbance_problems(s: Scenario) -> list[Problem]:
    problems = []
    has_any = any(d is not None for d in s.disturbances)
    if s.variant in ("internal_model", "observer") and not has_any:
        problems.append(
            Problem(
                "controller.variant",
                f"is {s.variant}, but the scenario has no disturbance for it to reject.",
                "add a disturbance section or use variant: plain",
            )
        )
    for i, d in enumerate(s.disturbances, start=1):
        if d is None:
            continue
        where = f"disturbance (agent {i})"
        e = d.exosystem
        if not is_skew(e.phi):
            problems.append(
                Problem(
                    f"{where}.Phi",
                    f"is not skew-symmetric (max |Phi + Phi^T| = {skew_defect(e.phi):.3g}).",
                    "use Phi^d_i with Phi^T = -Phi (Prop. 3)",
                )
            )
        if s.variant == "internal_model" and not np.allclose(d.g, e.gamma.T, atol=TOLERANCE):
            problems.append(
                Problem(
                    f"{where}.G",
                    "differs from Gamma^T; Prop. 3 needs G^d_i = Gamma^d_i^T (eq. choice.d).",
                    "remove G (it defaults to Gamma^T) or set it to Gamma^T",
                )
            )
        if s.variant == "observer":
            try:
                rank = observability_rank(e.gamma, e.phi)
            except ValueError as exc:
                problems.append(
                    Problem(where, f"(Gamma^d, Phi^d): {exc}.", "scale Phi^d and Gamma^d down")
                )
                continue
            if rank < e.phi.shape[0]:
                problems.append(
                    Problem(
                        where,
                        f"(Gamma^d, Phi^d) is not observable (rank "
                        f"{rank} < {e.phi.shape[0]}); the Sec. 5 observer "
                        "cannot estimate the disturbance.",
                        "choose Gamma^d so that the pair is observable",
                    )
                )
            else:
                problems += _observer_problems(s, i)
    return problems


def _observer_problems(s: Scenario, agent: int) -> list[Problem]:
    observer = s.rejection(agent)
    assert isinstance(observer, ObserverRejection), "called for the observer variant only"
    worst = float(np.max(np.linalg.eigvals(observer.error_matrix()).real))
    if worst < -TOLERANCE:
        return []
    return [
        Problem(
            f"controller.observer_gain (agent {agent})",
            f"leaves the estimation error system (eq. est.err.var) not Hurwitz "
            f"(largest real part of an eigenvalue {worst:.3g}).",
            "use H_i > 0 and G^d_i = Gamma^d_i^T (the default)",
        )
    ]


def _guarantee_problems(s: Scenario) -> list[Problem]:
    result = covering(s)
    if result.covered:
        return []
    return [Problem("controller.variant", result.why_not, result.fix)]
