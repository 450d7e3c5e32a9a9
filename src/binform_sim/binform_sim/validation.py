"""What the paper's results need of a scenario, checked before anything starts.

- the graph is connected (Sec. 2) and z* lies in range(B^T (x) I_p) (eq. a8): every cycle closes;
- Phi and every Phi^d_i are skew-symmetric (eq. Phi, Prop. 3);
- a follower internal model needs (Gamma^v, Phi) observable and G = Gamma^v^T (Prop. 2);
- the Prop. 3 internal model needs G^d_i = Gamma^d_i^T (eq. choice.d), and z~ -> 0 only in
  Case I (constant signals, nonsingular Gammas; Cor. 1) or Case II (v* known to all,
  harmonic disturbances of the corollary's form, a tree; Cor. 2);
- the Sec. 5 observer needs (Gamma^d_i, Phi^d_i) observable and a Hurwitz error system
  (eq. est.err.var).

With ``validation.require_guarantee: false`` a run outside these results is allowed (for
experiments); the structural checks (shapes, connectivity, feasibility) always apply.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from binform_sim.graph import Cycle, components, fundamental_cycles, is_tree, short_cycles
from binform_sim.scenario import Problem, Scenario

Array = NDArray[np.float64]
TOLERANCE = 1e-9


def is_skew(a: Array) -> bool:
    return bool(np.max(np.abs(a + a.T), initial=0.0) <= TOLERANCE * max(1.0, np.abs(a).max(
        initial=0.0)))


def observability_rank(c: Array, a: Array) -> int:
    """Rank of [C; CA; ...; CA^{n-1}]."""
    n = a.shape[0]
    blocks, block = [], c
    for _ in range(n):
        blocks.append(block)
        block = block @ a
    return int(np.linalg.matrix_rank(np.vstack(blocks), tol=1e-9)) if n else 0


def is_harmonic_case_ii(phi: Array, gamma: Array) -> bool:
    """The form of Cor. 2: Phi^d = blockdiag([[0, w_l], [-w_l, 0]]), w_l != 0, and
    Gamma^d = blockdiag(Gamma_l) with nonzero 1x2 blocks, one pair per axis l."""
    p = gamma.shape[0]
    if phi.shape != (2 * p, 2 * p):
        return False
    expected_phi, expected_gamma = np.zeros_like(phi), np.zeros_like(gamma)
    for axis in range(p):
        s = slice(2 * axis, 2 * axis + 2)
        omega = phi[2 * axis, 2 * axis + 1]
        if omega == 0 or not gamma[axis, s].any():
            return False
        expected_phi[s, s] = [[0.0, omega], [-omega, 0.0]]
        expected_gamma[axis, s] = gamma[axis, s]
    return bool(np.allclose(phi, expected_phi, atol=TOLERANCE)
                and np.allclose(gamma, expected_gamma, atol=TOLERANCE))


def validate(s: Scenario) -> list[Problem]:
    """Every reason the scenario must not run (empty when it may)."""
    problems = _graph_problems(s)
    problems += _velocity_problems(s)
    problems += _disturbance_problems(s)
    if s.require_guarantee:
        problems += _guarantee_problems(s)
    return problems


def _graph_problems(s: Scenario) -> list[Problem]:
    if not s.edges:
        return []
    parts = components(s.n, s.edges)
    if len(parts) > 1:
        listed = "; ".join("{" + ", ".join(map(str, part)) + "}" for part in parts)
        return [Problem("graph", f"is not connected: {len(parts)} components {listed}.",
                        "add edges that join the components (the paper needs a connected "
                        "graph)")]
    scale = TOLERANCE * max(1.0, float(np.abs(s.z_star).max()))

    def is_open(cycle: Cycle) -> bool:
        return float(np.max(np.abs(cycle.closure(s.z_star)))) > scale

    # The short cycles name what a person would check; the basis makes the test complete.
    open_cycles = [c for c in short_cycles(s.n, s.edges) if is_open(c)] or \
        [c for c in fundamental_cycles(s.n, s.edges) if is_open(c)]
    return [Problem("formation.z_star",
                    f"is not in range(B^T): {cycle.describe()} does not close, the sum is "
                    f"[{', '.join(f'{g:.6g}' for g in cycle.closure(s.z_star))}] instead of 0.",
                    "choose z* as differences of one set of positions (formation.positions "
                    "does that for you); check the sign of each edge's entries around this "
                    "cycle") for cycle in open_cycles]


def _velocity_problems(s: Scenario) -> list[Problem]:
    problems = []
    v = s.velocity
    if not is_skew(v.phi):
        problems.append(Problem("reference_velocity.Phi", "is not skew-symmetric "
                                f"(max |Phi + Phi^T| = {np.abs(v.phi + v.phi.T).max():.3g}).",
                                "use Phi with Phi^T = -Phi (eq. Phi of Prop. 2)"))
    if s.known_to == "leader":
        if s.leader is None:
            problems.append(Problem("reference_velocity.leader", "is missing: v* is known to "
                                    "the leader only, but no leader is named.",
                                    "set leader: <agent number>, or known_to: all"))
        if observability_rank(v.gamma, v.phi) < v.phi.shape[0]:
            problems.append(Problem("reference_velocity", "(Gamma, Phi) is not observable "
                                    f"(rank {observability_rank(v.gamma, v.phi)} < "
                                    f"{v.phi.shape[0]}); followers cannot recover v*.",
                                    "choose Gamma so that (Gamma, Phi) is observable (Prop. 2)"))
        if not np.allclose(s.follower_g, v.gamma.T, atol=TOLERANCE):
            problems.append(Problem("reference_velocity.G", "differs from Gamma^T; Prop. 2 "
                                    "needs G = Gamma^v^T (eq. breve.G).",
                                    "remove G (it defaults to Gamma^T) or set it to Gamma^T"))
    return problems


def _disturbance_problems(s: Scenario) -> list[Problem]:
    problems = []
    has_any = any(d is not None for d in s.disturbances)
    if s.variant in ("internal_model", "observer") and not has_any:
        problems.append(Problem("controller.variant", f"is {s.variant}, but the scenario has "
                                "no disturbance for it to reject.",
                                "add a disturbance section or use variant: plain"))
    for i, d in enumerate(s.disturbances, start=1):
        if d is None:
            continue
        where = f"disturbance (agent {i})"
        e = d.exosystem
        if not is_skew(e.phi):
            problems.append(Problem(f"{where}.Phi", "is not skew-symmetric (max |Phi + Phi^T| "
                                    f"= {np.abs(e.phi + e.phi.T).max():.3g}).",
                                    "use Phi^d_i with Phi^T = -Phi (Prop. 3)"))
        if s.variant == "internal_model" and not np.allclose(d.g, e.gamma.T, atol=TOLERANCE):
            problems.append(Problem(f"{where}.G", "differs from Gamma^T; Prop. 3 needs "
                                    "G^d_i = Gamma^d_i^T (eq. choice.d).",
                                    "remove G (it defaults to Gamma^T) or set it to Gamma^T"))
        if s.variant == "observer":
            rank = observability_rank(e.gamma, e.phi)
            if rank < e.phi.shape[0]:
                problems.append(Problem(where, f"(Gamma^d, Phi^d) is not observable (rank "
                                        f"{rank} < {e.phi.shape[0]}); the Sec. 5 observer "
                                        "cannot estimate the disturbance.",
                                        "choose Gamma^d so that the pair is observable"))
            else:
                problems += _observer_problems(s, i)
    return problems


def _observer_problems(s: Scenario, agent: int) -> list[Problem]:
    observer = s.agent_config(agent).observer
    assert observer is not None
    worst = float(np.max(np.linalg.eigvals(observer.error_matrix()).real))
    if worst < -TOLERANCE:
        return []
    return [Problem(f"controller.observer_gain (agent {agent})",
                    f"leaves the estimation error system (eq. est.err.var) not Hurwitz "
                    f"(largest real part of an eigenvalue {worst:.3g}).",
                    "use H_i > 0 and G^d_i = Gamma^d_i^T (the default)")]


def _guarantee_problems(s: Scenario) -> list[Problem]:
    has_any = any(d is not None for d in s.disturbances)
    off = " or set validation.require_guarantee: false to run it as an experiment"
    if s.variant == "plain" and has_any:
        return [Problem("controller.variant", "is plain but the agents are disturbed; no "
                        "result of the paper says the formation is reached.",
                        "use internal_model (Prop. 3) or observer (Sec. 5)," + off)]
    if s.variant != "internal_model":
        return []
    disturbed = [d for d in s.disturbances if d is not None]
    constant = (not s.velocity.phi.any() and all(not d.exosystem.phi.any() for d in disturbed)
                and all(_nonsingular(d.exosystem.gamma) for d in disturbed))
    # Cor. 1 is Prop. 3 in Prop. 2's setting: its proof needs the followers' velocity
    # internal model (eta~' = 0 on the limit set forces (B (x) I) w = 0, hence theta~ = 0).
    # With v* known to all there is no eta, and the limit set holds constant, zero-sum
    # theta~ != 0, even z~ != 0 with saturated signs (measured on a 3-agent triangle).
    case_i = constant and s.known_to == "leader" and _nonsingular(s.velocity.gamma)
    if case_i:
        return []
    harmonic = all(is_harmonic_case_ii(d.exosystem.phi, d.exosystem.gamma) for d in disturbed)
    reasons = []
    if constant and s.known_to == "all":
        reasons.append("Case I needs v* known to the leader only (reference_velocity."
                       "known_to: leader): Cor. 1 relies on the followers' velocity internal "
                       "model, and with v* known to all a constant disturbance can leave z~ "
                       "and theta~ at nonzero constants")
    if s.known_to != "all":
        reasons.append("v* is not known to all agents (reference_velocity.known_to: all)")
    if not is_tree(s.n, s.edges):
        cycles = fundamental_cycles(s.n, s.edges)
        reasons.append(f"the graph is not a tree ({len(cycles)} independent cycle"
                       f"{'s' if len(cycles) != 1 else ''}, e.g. "
                       f"{cycles[0].describe() if cycles else ''}); keep a spanning tree of "
                       f"{s.n - 1} edges")
    if not harmonic:
        reasons.append("the disturbances are not of Cor. 2's form (Phi^d_i = blockdiag of "
                       "[[0, w], [-w, 0]] with w != 0 per axis, Gamma^d_i blockdiag)")
    if not reasons:
        return []
    return [Problem("controller.variant", "internal_model reaches the formation only in "
                    "Case I (constant v* and disturbances, Cor. 1) or Case II (Cor. 2); this "
                    "scenario is in neither: " + "; ".join(reasons) + ".",
                    "meet Case I or Case II, use variant: observer (Sec. 5)," + off)]


def _nonsingular(a: Array) -> bool:
    return a.shape[0] == a.shape[1] and np.linalg.matrix_rank(a) == a.shape[0]
