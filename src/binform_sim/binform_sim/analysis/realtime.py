"""A realtime run's timing read back, and the band it predicts (ROS-free).

The theory is for continuous time; a lockstep run holds each sign for dt, and its errors
settle in a band that grows linearly with dt (READING_GUIDE, "What to expect numerically";
measured for paper run A: tail max |z~| = kappa dt with kappa = 25-31 1/s for dt = 10-60 ms,
15 s runs). In lockstep the information the plant applies over [t_k, t_k + dt) was sampled at
t_k: on average dt / 2 old. In a realtime run it passes three holds, each measured as the
age at use (binform_common.timing): the odometry the sensor samples (a_o), the signs an agent
uses (a_s) and the command the plant applies (a_c), and the command is then held for the
control period T_c. The lockstep run with the same average staleness has

    h_eff = T_c + 2 (a_o + a_s + a_c)        (mean ages)

and the realtime run's band is expected near kappa h_eff.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

SENSOR, PLANT = "coarse_sensor", "plant_sim"


def _mean_age(stats: Mapping[str, Any]) -> float | None:
    """A node's mean age at use in s, from run.json (age_at_use.mean_s) or a diagnostics
    message (age_mean)."""
    age = stats.get("age_at_use")
    value = age.get("mean_s") if isinstance(age, Mapping) else stats.get("age_mean")
    return float(value) if isinstance(value, (int, float)) else None


def mean_ages(nodes: Mapping[str, Mapping[str, Any]]) -> dict[str, float | None]:
    """a_o (the sensor's), a_s (the agents' mean) and a_c (the plant's) in seconds."""
    agents = [_mean_age(v) for k, v in nodes.items() if k.startswith("agent_")]
    known = [a for a in agents if a is not None]
    return {
        "odometry_at_sensor_s": _mean_age(nodes.get(SENSOR, {})),
        "signs_at_agents_s": sum(known) / len(known) if known else None,
        "commands_at_plant_s": _mean_age(nodes.get(PLANT, {})),
    }


def effective_hold_s(control_period_s: float, ages_s: Mapping[str, float | None]) -> float | None:
    """h_eff = T_c + 2 (a_o + a_s + a_c): the hold of the lockstep run whose information is
    as stale on average (see the module); None if an age is unknown."""
    if any(a is None for a in ages_s.values()):
        return None
    return control_period_s + 2.0 * sum(a for a in ages_s.values() if a is not None)


def realtime_block(
    nodes: Mapping[str, Mapping[str, Any]], control_rate_hz: float, tail_max: float
) -> dict[str, Any]:
    """What metrics.json and the report say of a realtime run's timing."""
    ages = mean_ages(nodes)
    hold = effective_hold_s(1.0 / control_rate_hz, ages)
    counts = {
        name: {
            key: stats.get(key)
            for key in ("ticks", "overruns", "lost_ticks", "stale", "late", "not_ready")
            if key in stats
        }
        for name, stats in nodes.items()
    }
    return {
        "mean_age_s": ages,
        "effective_hold_s": hold,
        "band_per_hold": tail_max / hold if hold else None,
        "counts": counts,
    }
