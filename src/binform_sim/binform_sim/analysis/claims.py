"""The paper's claims for one run, each checked with explicit thresholds and a verdict.

The claims are those of the result that covers the run (Props. 1-3, Cor. 1-2, Sec. 5; see
:mod:`binform_sim.scenario.paper_results`), as the captions of Sec. 6 state them:

* formation reached: tail max |z~| < tolerance (absolute, metres);
* a signal that the paper proves tends to zero (xi, v^r_i - v*, theta~, xi~) "converged to its
  band" when its tail max is at most :data:`REL_CONVERGED` of its peak over the run, and is
  "shrinking" (not yet settled at T) when at most :data:`REL_SHRINKING` of it.

The tests of the paper's runs use these same thresholds.
"""

from __future__ import annotations

from typing import Any

from binform_sim.scenario import Scenario
from binform_sim.scenario.paper_results import PaperResult, covering

REL_CONVERGED = 0.2  # tail max <= 20 % of the peak: converged to the sampling band
REL_SHRINKING = 0.5  # tail max <= 50 % of the peak: decaying, not settled at T


def relative_verdict(tail: float, peak: float) -> tuple[float, str]:
    """(tail / peak, verdict) of a signal the paper proves tends to 0."""
    ratio = tail / peak if peak > 0 else 0.0
    if ratio <= REL_CONVERGED:
        return ratio, "met"
    if ratio <= REL_SHRINKING:
        return ratio, "shrinking, not settled at T"
    return ratio, "not met"


def secs(value: float | None) -> str:
    return "never" if value is None else f"{value:.4g} s"


def _relative_claim(
    claim: str, paper: str, summary: dict[str, float] | None, symbol: str
) -> dict[str, Any]:
    """A signal the paper proves tends to 0: compare its tail max with its peak."""
    criterion = (
        f"tail max {symbol} <= {REL_CONVERGED:g} x peak (converged); "
        f"<= {REL_SHRINKING:g} x peak (shrinking)"
    )
    if summary is None:
        return {
            "claim": claim,
            "paper": paper,
            "criterion": criterion,
            "measured": "signal not present",
            "verdict": "n/a",
            "met": None,
        }
    peak, tail = summary["peak"], summary["tail_max"]
    ratio, verdict = relative_verdict(tail, peak)
    met = verdict == "met"
    return {
        "claim": claim,
        "paper": paper,
        "criterion": criterion,
        "measured": f"tail max {tail:.4g}, peak {peak:.4g} (ratio {ratio:.3f})",
        "ratio": ratio,
        "verdict": verdict,
        "met": met,
    }


def paper_claims(scenario: Scenario, metrics: dict[str, Any]) -> list[dict[str, Any]]:
    """What the paper claims for this kind of run, each with the numbers and a verdict."""
    kind = covering(scenario)
    covered = kind.covered
    fe = metrics["formation_error"]
    tol = metrics["tolerance"]
    where = kind.result if covered else "no result covers this run (measured only)"
    claims: list[dict[str, Any]] = [
        {
            "claim": "formation reached (z~ -> 0)",
            "paper": where,
            "criterion": f"tail max |z~| < tolerance {tol:g} m",
            "measured": f"tail max {fe['tail_max']:.4g} m (from {fe['initial']:.4g} m); stays "
            f"below {tol:g} m from t = {secs(fe['settling_time'])}",
            "verdict": "met" if fe["tail_max"] < tol else "not met",
            "met": bool(fe["tail_max"] < tol),
        }
    ]
    if scenario.known_to == "all":
        claims.append(
            {
                "claim": "reference velocities tracked (v^r_i = v*)",
                "paper": where,
                "criterion": "v* known to every agent",
                "measured": "v^r_i = v* by construction",
                "verdict": "met (trivially)",
                "met": True,
            }
        )
    else:
        claims.append(
            _relative_claim(
                "reference velocities tracked (v^r_i -> v*, eta~ -> 0)",
                where,
                metrics["reference_velocity_error"],
                "max_i |v^r_i - v*|",
            )
        )
    claims.append(
        _relative_claim(
            "velocity error xi -> 0 (agents move with v*)", where, metrics["xi"], "max_i |xi_i|"
        )
    )
    return [*claims, *_disturbance_claims(scenario, kind, metrics)]


def _disturbance_claims(
    scenario: Scenario, kind: PaperResult, metrics: dict[str, Any]
) -> list[dict[str, Any]]:
    """What the paper claims of the disturbance (and the observer) in this kind of run."""
    claims: list[dict[str, Any]] = []
    if kind.key in ("case_i", "observer"):
        paper = "Cor. 1 (Case I)" if kind.key == "case_i" else "Sec. 5"
        claim = _relative_claim(
            "disturbance rejected (theta~ -> 0)", paper, metrics["theta_error"], "max_i |theta~_i|"
        )
        d = metrics["disturbance_error"]
        if d is not None:
            claim["measured"] += (
                f"; d~ = d^ - d: tail max {d['tail_max']:.4g}, peak {d['peak']:.4g}"
            )
        claims.append(claim)
        if kind.key == "observer":
            claims.append(
                _relative_claim(
                    "observer error xi~ = xi - xi^ -> 0",
                    "Sec. 5",
                    metrics["xi_error"],
                    "max_i |xi~_i|",
                )
            )
    elif kind.key == "case_ii":
        th = metrics["theta_error"]
        claims.append(
            {
                "claim": "theta~ -> 0",
                "paper": "Cor. 2 (Case II)",
                "criterion": "not claimed: Cor. 2 proves z~ -> 0 and xi -> 0 only",
                "measured": f"tail max {th['tail_max']:.4g}, peak {th['peak']:.4g}"
                if th
                else "signal not present",
                "verdict": "not claimed",
                "met": None,
            }
        )
    elif any(d is not None for d in scenario.disturbances):
        th = metrics["theta_error"]
        claims.append(
            {
                "claim": "disturbance rejected",
                "paper": "none",
                "criterion": "no result of the paper covers this combination",
                "measured": f"tail max |theta~| {th['tail_max']:.4g}"
                if th
                else "no disturbance model",
                "verdict": "not claimed",
                "met": None,
            }
        )
    return claims


def claims_met(metrics: dict[str, Any]) -> bool:
    """True when every claim the paper makes for this run was met (n/a ones ignored)."""
    return all(c["met"] is not False for c in metrics["claims"])
