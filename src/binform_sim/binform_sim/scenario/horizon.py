"""What a scenario's numbers make of its run over the whole horizon, decided before it starts,
cheaply: the RK4 sub-steps of each cubic plant, and whether an exosystem's state stays finite.

- The cubic plant xi' = -a xi - c xi^3 + b (u + d) (eq. d1) is integrated by RK4 with
  n = ceil(rate dt / RK4_STEP) sub-steps per step, rate = a + 3 c |xi|^2
  (:func:`binform_sim.plant.dynamics.rk4_substeps`, which caps n at run time). Along the
  run |xi| stays below X = max(|xi(0)|, b (deg + 2 |d|) / a) per axis: the drift dominates
  every input beyond it (|u^_i| <= deg_i per axis, eq. u; |d_i| <= |Gamma^d_i| |w^d_i(0)|,
  a skew Phi^d_i keeps |w^d_i|; the rejection term is counted once more). n at X is
  bounded by MAX_SUBSTEPS per step, and the run's sub-steps in all by MAX_STEPS.
- An exosystem w' = Phi w has |w(t)| <= |w(0)| e^(mu t), mu the largest eigenvalue of
  (Phi + Phi^T) / 2: a Phi that is skew only within the tolerance of validation can still
  grow its output past MAX_STATE within time.duration.
"""

from __future__ import annotations

import math

import numpy as np

from binform_common.exosystem import Exosystem
from binform_sim.plant.dynamics import RK4_STEP, AgentPlant
from binform_sim.scenario.model import Problem, Scenario
from binform_sim.scenario.numbers import MAX_STEPS

MAX_SUBSTEPS = 1000  # RK4 sub-steps of one plant in one step
MAX_STATE = 1e150  # of any state along a run: its squares and cubes stay finite


def substeps_bound(s: Scenario, agent: int, degree: int) -> float:
    """The RK4 sub-steps per step agent ``agent`` (1-based, ``degree`` edges) needs at the
    largest |xi| its run can reach (1 for a linear plant, which is not integrated by RK4)."""
    model = s.plants[agent - 1]
    if model.family != "cubic":
        return 1.0
    disturbance = s.disturbances[agent - 1]
    exo = disturbance.exosystem if disturbance is not None else None
    d = _output_bound(exo) if exo is not None else 0.0
    xi0 = float(np.max(np.abs(s.xi0[agent - 1]), initial=0.0))
    x = max(xi0, model.b * (degree + 2 * d) / model.a)
    rate = AgentPlant(model=model, p=s.p, dt=s.dt, disturbance=exo).rate_bound(np.full(s.p, x))
    need = rate * s.dt / RK4_STEP  # rk4_substeps() without its cap at run time
    return float(max(1, math.ceil(need))) if math.isfinite(need) else math.inf


def _substeps_problems(s: Scenario) -> list[Problem]:
    """The cubic plant that needs the most RK4 sub-steps, if it needs too many."""
    cubic = [i for i, model in enumerate(s.plants, start=1) if model.family == "cubic"]
    if not cubic:
        return []
    ends = np.array(s.edges, dtype=np.intp).reshape(-1)
    degrees = np.bincount(ends, minlength=s.n + 1)
    need = {i: substeps_bound(s, i, int(degrees[i])) for i in cubic}
    worst = max(need, key=lambda i: need[i])
    n = need[worst]
    if n <= MAX_SUBSTEPS and n * s.steps <= MAX_STEPS:
        return []
    where = "plant" + (f".per_agent.{worst}" if _has_own_plant(s, worst) else "")
    return [
        Problem(
            where,
            f"makes agent {worst}'s cubic plant need {n:.3g} RK4 sub-steps per step of "
            f"dt={s.dt:g} ({n * s.steps:.3g} in the run), more than {MAX_SUBSTEPS} per step "
            f"or {MAX_STEPS:.0e} in all: a + 3 c |xi|^2 is too fast for dt.",
            "lower a, b or c, xi(0) or time.dt (or shorten the run)",
        )
    ]


def _output_bound(e: Exosystem) -> float:
    """|Gamma w(0)| bound at any time of a norm-keeping exosystem: |Gamma|_2 |w(0)|."""
    gamma = float(np.linalg.norm(e.gamma, 2)) if e.gamma.size else 0.0
    return gamma * float(np.linalg.norm(e.w0))


def growth_exponent(e: Exosystem, duration: float) -> float:
    """log10 of the bound on |Gamma w(t)| over [0, duration] (-inf for a zero output)."""
    phi = e.phi
    mu = float(np.max(np.linalg.eigvalsh((phi + phi.T) / 2.0), initial=0.0)) if phi.size else 0.0
    bound = _output_bound(e)
    if bound == 0.0:
        return -math.inf
    return math.log10(bound) + max(mu, 0.0) * duration / math.log(10.0)


def horizon_problems(s: Scenario) -> list[Problem]:
    """Every reason the run's numbers are meaningless over its horizon (empty: none)."""
    problems = _substeps_problems(s)
    exosystems = [("reference_velocity", s.velocity)] + [
        (f"disturbance (agent {i})", d.exosystem)
        for i, d in enumerate(s.disturbances, start=1)
        if d is not None
    ]
    for where, e in exosystems:
        exponent = growth_exponent(e, s.duration)
        if exponent > math.log10(MAX_STATE):
            problems.append(
                Problem(
                    f"{where}.Phi",
                    f"lets the output Gamma w grow to 1e{exponent:.0f} within time.duration "
                    f"(|w(t)| <= |w(0)| e^(mu t), mu = the largest eigenvalue of "
                    "(Phi + Phi^T)/2): the run's states would not stay finite.",
                    "make Phi skew-symmetric (Phi^T = -Phi), or shorten the run",
                )
            )
    return problems


def _has_own_plant(s: Scenario, agent: int) -> bool:
    plant = s.document.get("plant") if isinstance(s.document, dict) else None
    per_agent = plant.get("per_agent") if isinstance(plant, dict) else None
    return isinstance(per_agent, dict) and agent in per_agent
