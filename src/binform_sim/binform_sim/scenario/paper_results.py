"""Which result of the paper covers a scenario: the one place that decides it.

Validation refuses a scenario that no result covers (unless ``validation.require_guarantee:
false``), the report checks the claims of the result that covers it, and the figures carry
the paper's figure numbers of the Sec. 6 run it reproduces; all three ask :func:`covering`.

- no disturbance: Prop. 1 (v* known to every agent) or Prop. 2 (the leader only);
- the Prop. 3 internal model: Case I (Cor. 1: constant v* and d, nonsingular Gammas, v* known
  to the leader only) or Case II (Cor. 2: v* known to all, harmonic d of the corollary's
  form, a tree);
- the Sec. 5 observer (its structural needs, observability and a Hurwitz error system, are
  checked by validation);
- a disturbance with the plain controller, or the internal model outside Cases I and II:
  no result.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from binform_common.discretize import Array
from binform_sim.scenario.graph import fundamental_cycles, is_tree
from binform_sim.scenario.model import AgentDisturbance, Scenario

TOLERANCE = 1e-9
SEC6_SETUP = (5, 2)  # N, p of the paper's Sec. 6 simulations: figure numbers apply to these


@dataclass(frozen=True)
class PaperResult:
    """The result of the paper that covers a scenario (key ``none`` if none does)."""

    key: str  # leader_only | known_velocity | case_i | case_ii | observer | none
    result: str  # the paper's result, as the report names it
    paper_run: str | None  # A..D where the scenario is one of Sec. 6's set-ups
    paper_figures: dict[str, str] = field(default_factory=dict)  # name -> "Fig. 2 [fig:f3]"
    why_not: str = ""  # key none: why no result covers it ...
    fix: str = ""  # ... and what would make one cover it

    @property
    def covered(self) -> bool:
        return self.key != "none"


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
    return bool(
        np.allclose(phi, expected_phi, atol=TOLERANCE)
        and np.allclose(gamma, expected_gamma, atol=TOLERANCE)
    )


def _nonsingular(a: Array) -> bool:
    return bool(a.shape[0] == a.shape[1] and np.linalg.matrix_rank(a) == a.shape[0])


def _figures(s: Scenario, result: PaperResult) -> PaperResult:
    """Figure numbers and the Sec. 6 run letter only for Sec. 6's set-up."""
    if (s.n, s.p) == SEC6_SETUP:
        return result
    return PaperResult(result.key, result.result, None)


def covering(s: Scenario) -> PaperResult:
    """The result of the paper that covers ``s``."""
    disturbed = [d for d in s.disturbances if d is not None]
    if not disturbed:
        if s.known_to == "all":
            return PaperResult("known_velocity", "Prop. 1 (v* known to every agent)", None)
        return _figures(
            s,
            PaperResult(
                "leader_only",
                "Prop. 2 (v* known to the leader only)",
                "A",
                {
                    "trajectories": "Fig. 1 [fig:f2]",
                    "switching": "Fig. 2 [fig:f3]",
                    "velocities": "Fig. 3 [fig:f5]",
                },
            ),
        )
    off = " or set validation.require_guarantee: false to run it as an experiment"
    if s.variant == "observer":
        return _figures(
            s,
            PaperResult(
                "observer",
                "Sec. 5 (observer-based disturbance rejection)",
                "D",
                {"disturbance": "Fig. 8 [fig:f12]", "switching": "Fig. 9 [fig:f13]"},
            ),
        )
    if s.variant == "plain":
        return PaperResult(
            "none",
            "none (outside the paper's results)",
            None,
            why_not="is plain but the agents are disturbed; no result of the "
            "paper says the formation is reached.",
            fix="use internal_model (Prop. 3) or observer (Sec. 5)," + off,
        )
    return _internal_model(s, disturbed, off)


def _internal_model(s: Scenario, disturbed: list[AgentDisturbance], off: str) -> PaperResult:
    """The internal-model variant under disturbances: Case I (Cor. 1) or Case II (Cor. 2),
    else why neither covers the scenario."""
    constant = (
        not s.velocity.phi.any()
        and all(not d.exosystem.phi.any() for d in disturbed)
        and all(_nonsingular(d.exosystem.gamma) for d in disturbed)
    )
    # Cor. 1 is Prop. 3 in Prop. 2's setting: its proof needs the followers' velocity
    # internal model (eta~' = 0 on the limit set forces (B (x) I) w = 0, hence theta~ = 0).
    # With v* known to all there is no eta, and the limit set holds constant, zero-sum
    # theta~ != 0, even z~ != 0 with saturated signs (measured on a 3-agent triangle).
    if constant and s.known_to == "leader" and _nonsingular(s.velocity.gamma):
        return _figures(
            s,
            PaperResult(
                "case_i",
                "Prop. 3, Case I (Cor. 1: constant v* and d)",
                "B",
                {"disturbance": "Fig. 4 [fig:f7]", "switching": "Fig. 5 [fig:f8]"},
            ),
        )
    tree = is_tree(s.n, s.edges)
    harmonic = all(is_harmonic_case_ii(d.exosystem.phi, d.exosystem.gamma) for d in disturbed)
    if s.known_to == "all" and tree and harmonic:
        return _figures(
            s,
            PaperResult(
                "case_ii",
                "Prop. 3, Case II (Cor. 2: known v*, harmonic d, tree)",
                "C",
                {"disturbance": "Fig. 6 [fig:f10]", "switching": "Fig. 7 [fig:f11]"},
            ),
        )
    return PaperResult(
        "none",
        "none (outside the paper's results)",
        None,
        why_not="internal_model reaches the formation only in Case I (constant "
        "v* and disturbances, Cor. 1) or Case II (Cor. 2); this scenario is in "
        "neither: " + "; ".join(_not_case_i_or_ii(s, constant, tree, harmonic)) + ".",
        fix="meet Case I or Case II, use variant: observer (Sec. 5)," + off,
    )


def _not_case_i_or_ii(s: Scenario, constant: bool, tree: bool, harmonic: bool) -> list[str]:
    """What keeps the scenario out of Case I and Case II, one reason each."""
    reasons = []
    if constant and s.known_to == "all":
        reasons.append(
            "Case I needs v* known to the leader only (reference_velocity."
            "known_to: leader): Cor. 1 relies on the followers' velocity internal "
            "model, and with v* known to all a constant disturbance can leave z~ "
            "and theta~ at nonzero constants"
        )
    if s.known_to != "all":
        reasons.append("v* is not known to all agents (reference_velocity.known_to: all)")
    if not tree:
        cycles = fundamental_cycles(s.n, s.edges)
        reasons.append(
            f"the graph is not a tree ({len(cycles)} independent cycle"
            f"{'s' if len(cycles) != 1 else ''}, e.g. "
            f"{cycles[0].describe() if cycles else ''}); keep a spanning tree of "
            f"{s.n - 1} edges"
        )
    if not harmonic:
        reasons.append(
            "the disturbances are not of Cor. 2's form (Phi^d_i = blockdiag of "
            "[[0, w], [-w, 0]] with w != 0 per axis, Gamma^d_i blockdiag)"
        )
    return reasons
