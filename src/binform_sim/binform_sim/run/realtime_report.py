"""What run.json and the closing lines say of a realtime run: its rates, the real-time
factor achieved, and each timed node's timing."""

from __future__ import annotations

from typing import Any

from binform_sim.scenario import Scenario


def realtime_summary(scenario: Scenario, plant_wall: float | None) -> dict[str, Any]:
    """run.json's realtime keys: the rates, and the real-time factor achieved."""
    rates = scenario.rates
    return {
        "kind": "distributed-realtime",
        "mode": "realtime",
        "dt": 1.0 / rates.plant_rate_hz,
        "steps": rates.plant_steps(scenario.duration),
        "steps_per_s": None,
        "rates": {
            "plant_rate_hz": rates.plant_rate_hz,
            "odom_rate_hz": rates.odom_rate_hz,
            "sensor_rate_hz": rates.sensor_rate_hz,
            "control_rate_hz": rates.control_rate_hz,
            "real_time_factor": rates.real_time_factor,
            "command_timeout_s": rates.command_timeout_s,
        },
        "achieved_real_time_factor": scenario.duration / plant_wall if plant_wall else None,
    }


def realtime_text(stats: dict[str, Any]) -> str:
    """One line per timed node: age at use, jitter, overruns, stale (missed) and late."""
    lines = []
    for name, st in stats.items():
        age = st.get("age_at_use") or {}

        def ms(value: Any) -> str:
            return f"{value * 1e3:.1f}" if isinstance(value, (int, float)) else "-"

        lines.append(
            f"  {name}: age at use mean {ms(age.get('mean_s'))} / p99 {ms(age.get('p99_s'))} / "
            f"max {ms(age.get('max_s'))} ms, jitter rms {ms(st.get('jitter_rms_s'))} ms, "
            f"{st.get('overruns')} overruns of {st.get('ticks')} ticks, "
            f"{st.get('stale')} stale uses (missed), {st.get('late')} late"
        )
    return "\n".join(lines)
