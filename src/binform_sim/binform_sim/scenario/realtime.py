"""The ``realtime:`` section of a scenario: the rates of a realtime run and its real-time factor.

In ``binform run --mode realtime`` every node runs on its own timer
(docs/tutorials/realtime.md): the plant sim integrates at ``plant_rate_hz`` and publishes
odometry and velocity errors at ``odom_rate_hz``, the coarse sensor samples at
``sensor_rate_hz``, each agent updates at ``control_rate_hz`` with the signs it holds
(zero-order hold), and simulation time runs ``real_time_factor`` times as fast as wall time.
Lockstep runs ignore the section.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from binform_common.stamps import MAX_STAMP_S
from binform_common.timing import period_ns
from binform_sim.scenario.numbers import number, steps_problem

FIELDS = (
    "plant_rate_hz",
    "odom_rate_hz",
    "sensor_rate_hz",
    "control_rate_hz",
    "real_time_factor",
    "command_timeout_s",
)
DEFAULT_SENSOR_HZ = 100.0
DEFAULT_CONTROL_HZ = 100.0
MAX_WALL_TICK_HZ = 5000.0  # a Python timer does not keep up beyond this on the 2-core machine


@dataclass(frozen=True)
class RealtimeRates:
    """Rates in Hz of simulation time; sim time = real_time_factor x wall time."""

    plant_rate_hz: float
    odom_rate_hz: float
    sensor_rate_hz: float
    control_rate_hz: float
    real_time_factor: float = 1.0
    command_timeout_s: float = 0.5  # the plant applies zero to a command older than this

    @property
    def odom_every(self) -> int:
        """Plant steps between two odometry messages."""
        return round(self.plant_rate_hz / self.odom_rate_hz)

    def plant_steps(self, duration: float) -> int:
        return round(duration * self.plant_rate_hz)


def default_rates(dt: float) -> RealtimeRates:
    """The plant at 1/dt, sensor and control at 100 Hz (not above the plant), real time."""
    plant = 1.0 / dt
    sensor, control = min(DEFAULT_SENSOR_HZ, plant), min(DEFAULT_CONTROL_HZ, plant)
    return RealtimeRates(plant, sensor, sensor, control, 1.0, 0.5)


def realtime_problems(rates: RealtimeRates, duration: float) -> list[tuple[str, str, str]]:
    """Why these rates cannot run: (field, what is wrong, how to fix it) each."""
    out: list[tuple[str, str, str]] = []
    where = "realtime."
    for name in FIELDS:
        value = getattr(rates, name)
        if not value > 0:
            out.append((where + name, f"must be positive, got {value}.", f"set {where}{name} > 0"))
    if out:
        return out
    if rates.command_timeout_s < 2.0 / rates.control_rate_hz:
        out.append(
            (
                where + "command_timeout_s",
                f"is {rates.command_timeout_s:g} s, less than two control periods "
                f"({2.0 / rates.control_rate_hz:g} s): every command would expire.",
                "raise it, e.g. to 0.5",
            )
        )
    for name in FIELDS[:4]:
        try:
            period_ns(getattr(rates, name))
        except ValueError as exc:
            out.append(
                (where + name, f"{exc}; stamps carry whole nanoseconds.", "use e.g. 100, 250, 1000")
            )
    plant = rates.plant_rate_hz
    for name in FIELDS[1:4]:
        if getattr(rates, name) > plant:
            out.append(
                (
                    where + name,
                    f"is {getattr(rates, name):g} Hz, faster than the plant "
                    f"({plant:g} Hz); the plant must integrate at least as finely.",
                    f"lower it to at most {plant:g} or raise {where}plant_rate_hz",
                )
            )
    ratio = plant / rates.odom_rate_hz
    if abs(ratio - round(ratio)) > 1e-9 * ratio:
        out.append(
            (
                where + "odom_rate_hz",
                f"{plant:g} / {rates.odom_rate_hz:g} is not a whole number of plant steps.",
                "make plant_rate_hz a whole multiple of odom_rate_hz",
            )
        )
    steps = steps_problem(duration * plant, 1.0 / plant)
    if steps is not None:
        out.append(
            (where + "plant_rate_hz", f"at {plant:g} Hz, time.duration {steps[0]}", steps[1])
        )
    out += _timer_problems(rates, duration)
    wall = plant * rates.real_time_factor
    if wall > MAX_WALL_TICK_HZ:
        out.append(
            (
                where + "real_time_factor",
                f"makes the plant tick {wall:g} times per wall second, more than "
                f"{MAX_WALL_TICK_HZ:g}.",
                "lower real_time_factor or plant_rate_hz",
            )
        )
    return out


def _timer_problems(rates: RealtimeRates, duration: float) -> list[tuple[str, str, str]]:
    """Timers and timeouts a realtime run cannot make: a rate that never ticks within the
    run, a timeout or a run's wall time longer than a stamp holds (rclpy's timers and the
    nodes' clocks count int64 nanoseconds; r = 1e-300 made a timer period of 1e300 s)."""
    out = []
    for name in FIELDS[1:4]:
        if getattr(rates, name) * duration < 1.0:
            out.append(
                (
                    f"realtime.{name}",
                    f"is {getattr(rates, name):g} Hz: not one tick in time.duration "
                    f"({duration:g} s).",
                    f"raise it to at least {1.0 / duration:g}",
                )
            )
    if rates.command_timeout_s > MAX_STAMP_S:
        out.append(
            (
                "realtime.command_timeout_s",
                f"is {rates.command_timeout_s:g} s, more than a stamp holds ({MAX_STAMP_S} s).",
                "use e.g. 0.5",
            )
        )
    wall = duration / rates.real_time_factor
    if not wall <= MAX_STAMP_S:
        out.append(
            (
                "realtime.real_time_factor",
                f"is {rates.real_time_factor:g}: the run would last {wall:.3g} s of wall time, "
                f"more than a stamp holds ({MAX_STAMP_S} s).",
                "raise real_time_factor (1 is real time)",
            )
        )
    return out


def read_rates(
    section: dict[str, Any], dt: float
) -> tuple[RealtimeRates | None, list[tuple[str, str]]]:
    """The rates a ``realtime:`` mapping gives (defaults from :func:`default_rates`), or the
    fields whose values are not numbers a scenario holds, each with why (then None)."""
    base = default_rates(dt)
    values: dict[str, float] = {}
    bad: list[tuple[str, str]] = []
    for name in FIELDS:
        raw = section.get(name)
        if raw is None:
            continue
        try:
            values[name] = number(raw)
        except ValueError as exc:
            bad.append((name, str(exc)))
    if bad:
        return None, bad
    if "odom_rate_hz" not in values and "sensor_rate_hz" in values:
        values["odom_rate_hz"] = values["sensor_rate_hz"]  # odometry as often as it is sampled
    merged = {name: values.get(name, getattr(base, name)) for name in FIELDS}
    if "plant_rate_hz" in values:  # defaults never above the plant
        for name in ("odom_rate_hz", "sensor_rate_hz", "control_rate_hz"):
            if name not in values:
                merged[name] = min(merged[name], merged["plant_rate_hz"])
    return RealtimeRates(**merged), []
