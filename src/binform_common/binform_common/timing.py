"""Realtime bookkeeping, ROS-free: inputs held by zero-order hold, their age at use, the
period jitter and overruns of a node's timer.

In realtime mode (docs/tutorials/realtime.md) every node runs on its own timer. At each tick it
uses the latest sample it holds of each input (zero-order hold: the digital implementation
of the paper's sampled sign, Sec. 6), whatever its age; it never waits. This module counts
what that costs, per node:

- the *age at use* of every input, a = t_now - t_stamp (simulation seconds), the delay that
  adds to the hold period in the band the errors settle in (READING_GUIDE, "What to expect
  numerically");
- *stale* uses: a value older than two of its source's periods plus the node's own period,
  i.e. at least one fresh sample should have arrived and did not (a message missed or late;
  one period of slack for the unsynchronized phases and the delivery);
- *expired* uses: an input with a fallback (the plant's commands: zero) older than the
  node's input timeout is replaced by the fallback, as a robot base stops when its command
  stream goes silent (a cmd_vel timeout) instead of holding a stale command forever;
- *late* samples: a sample stamped earlier than the one already held (out of order),
  dropped (one stamped the same replaces it: a node whose clock has not advanced between
  two ticks stamps both alike);
- *jitter*: the deviation of each tick-to-tick interval from the nominal period, and
  *overruns*: ticks that came a whole period or more late (ticks lost) or whose work took
  longer than one period.

All times are integer nanoseconds; figures are reported in seconds of simulation time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

NS = 1e-9


@dataclass
class Histogram:
    """Count, mean, max and quantiles of non-negative durations (ns), in O(1) memory:
    ``bins`` bins of ``bin_ns`` each, the last holding everything beyond."""

    bin_ns: int = 100_000  # 0.1 ms
    bins: int = 20_000  # up to 2 s
    count: int = 0
    total_ns: int = 0
    max_ns: int = 0
    counts: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __post_init__(self) -> None:
        if self.counts.shape[0] != self.bins:
            self.counts = np.zeros(self.bins, dtype=np.int64)

    def add(self, value_ns: int) -> None:
        value_ns = max(0, value_ns)
        self.count += 1
        self.total_ns += value_ns
        self.max_ns = max(self.max_ns, value_ns)
        self.counts[min(value_ns // self.bin_ns, self.bins - 1)] += 1

    def quantile(self, q: float) -> float:
        """The q-quantile in seconds (upper edge of its bin; the max in the last bin)."""
        if not self.count:
            return math.nan
        index = int(np.searchsorted(np.cumsum(self.counts), max(1.0, q * self.count)))
        if index >= self.bins - 1:
            return self.max_ns * NS
        return min((index + 1) * self.bin_ns, self.max_ns) * NS

    def merge(self, other: Histogram) -> None:
        """Add ``other``'s samples (same bins)."""
        self.count += other.count
        self.total_ns += other.total_ns
        self.max_ns = max(self.max_ns, other.max_ns)
        self.counts += other.counts

    def summary(self) -> dict[str, float | int]:
        """count, mean, p50, p99 and max in seconds."""
        return {
            "count": self.count,
            "mean_s": self.total_ns / self.count * NS if self.count else math.nan,
            "p50_s": self.quantile(0.5),
            "p99_s": self.quantile(0.99),
            "max_s": self.max_ns * NS,
        }


@dataclass
class HeldInput:
    """One input under zero-order hold: the latest sample, its stamp, and its counts."""

    topic: str
    source_period_ns: int  # how often its publisher sends it (simulation time)
    value: Any = None
    stamp_ns: int = -1
    sequence: int = 0  # samples held so far (an initial value is number 0)
    used_sequence: int = -1  # the sample the last tick used
    received: int = 0
    late: int = 0  # samples stamped earlier than the one held: dropped
    fallback: Any = None  # used instead of a sample older than the timeout (if any)
    expired: int = 0  # ticks that used the fallback
    fresh: int = 0  # ticks that used a sample for the first time
    held: int = 0  # ticks that reused the sample of an earlier tick (zero-order hold)
    stale: int = 0  # ticks whose sample was older than 2 source periods + own period
    age: Histogram = field(default_factory=Histogram)

    def receive(self, stamp_ns: int, value: Any) -> bool:
        """Hold ``value`` unless it is older than the one held (then False, counted late)."""
        self.received += 1
        if stamp_ns < self.stamp_ns:
            self.late += 1
            return False
        self.value, self.stamp_ns = value, stamp_ns
        self.sequence += 1
        return True

    def use(self, now_ns: int, own_period_ns: int, timeout_ns: int = 0) -> Any:
        """The held value at a tick at ``now_ns``, its age and freshness counted; the
        fallback instead if there is one and the value is older than ``timeout_ns`` (> 0)."""
        if self.sequence == self.used_sequence:
            self.held += 1
        else:
            self.fresh += 1
            self.used_sequence = self.sequence
        age = now_ns - self.stamp_ns
        if age > 2 * self.source_period_ns + own_period_ns:
            self.stale += 1
        self.age.add(age)
        if timeout_ns > 0 and self.fallback is not None and age > timeout_ns:
            self.expired += 1
            return self.fallback
        return self.value

    def counts(self) -> dict[str, int]:
        return {
            "received": self.received,
            "fresh": self.fresh,
            "held": self.held,
            "stale": self.stale,
            "late": self.late,
            "expired": self.expired,
        }


class HoldBook:
    """Every input of a node under zero-order hold, in declaration order."""

    def __init__(self, own_period_ns: int, timeout_ns: int = 0) -> None:
        self.own_period_ns = own_period_ns
        self.timeout_ns = timeout_ns  # > 0: inputs with a fallback expire after it
        self.inputs: list[HeldInput] = []
        self.not_ready = 0  # ticks skipped because some input had never arrived

    def add(self, topic: str, source_period_ns: int, initial: Any = None) -> int:
        """A new input; with ``initial`` it is held from t = 0 (e.g. zero commands) and is
        the fallback once a sample is older than the timeout."""
        held = HeldInput(topic, source_period_ns)
        if initial is not None:
            held.value, held.stamp_ns, held.fallback = initial, 0, initial
        self.inputs.append(held)
        return len(self.inputs) - 1

    def receive(self, slot: int, stamp_ns: int, value: Any) -> bool:
        return self.inputs[slot].receive(stamp_ns, value)

    def missing(self) -> list[str]:
        """Inputs never received (and without an initial value)."""
        return [h.topic for h in self.inputs if h.value is None]

    def use(self, now_ns: int) -> list[Any] | None:
        """Every held value at a tick at ``now_ns``, or None (counted) if one has never
        arrived: a node that has not yet heard an input does not act."""
        if any(h.value is None for h in self.inputs):
            self.not_ready += 1
            return None
        return [h.use(now_ns, self.own_period_ns, self.timeout_ns) for h in self.inputs]

    def totals(self) -> dict[str, int]:
        """The counts summed over inputs, plus ticks skipped for want of an input."""
        out = {"received": 0, "fresh": 0, "held": 0, "stale": 0, "late": 0, "expired": 0}
        for h in self.inputs:
            for key, value in h.counts().items():
                out[key] += value
        out["not_ready"] = self.not_ready
        return out

    def age(self) -> Histogram:
        """Age at use over every input."""
        merged = Histogram()
        for h in self.inputs:
            merged.merge(h.age)
        return merged


@dataclass
class TickClock:
    """A timer's ticks against its nominal period (wall ns, from a steady clock), scaled to
    simulation time by the real-time factor r (sim = r x wall)."""

    period_wall_ns: int
    real_time_factor: float = 1.0
    ticks: int = 0
    overruns: int = 0  # ticks a period or more late, or whose work outlasted the period
    lost_ticks: int = 0  # periods with no tick at all
    jitter: Histogram = field(default_factory=lambda: Histogram(bin_ns=10_000))
    _last_ns: int = -1
    _sum_dev: float = 0.0
    _sum_dev2: float = 0.0

    def tick(self, wall_ns: int) -> None:
        """A tick started at ``wall_ns``."""
        self.ticks += 1
        if self._last_ns >= 0:
            interval = wall_ns - self._last_ns
            lost = interval // self.period_wall_ns - 1
            if lost > 0:
                self.lost_ticks += lost
                self.overruns += 1
            deviation = (interval - self.period_wall_ns) * self.real_time_factor
            self.jitter.add(round(abs(deviation)))
            self._sum_dev += deviation
            self._sum_dev2 += deviation * deviation
        self._last_ns = wall_ns

    def worked(self, work_wall_ns: int) -> None:
        """The tick's work took ``work_wall_ns``; longer than a period is an overrun."""
        if work_wall_ns > self.period_wall_ns:
            self.overruns += 1

    def summary(self) -> dict[str, float | int]:
        """ticks, overruns, lost ticks; jitter (|interval - period|, simulation seconds):
        rms, p99, max."""
        n = self.jitter.count
        rms = math.sqrt(self._sum_dev2 / n) * NS if n else math.nan
        return {
            "ticks": self.ticks,
            "overruns": self.overruns,
            "lost_ticks": self.lost_ticks,
            "jitter_rms_s": rms,
            "jitter_p99_s": self.jitter.quantile(0.99),
            "jitter_max_s": self.jitter.max_ns * NS,
        }


def wall_period_ns(sim_period_ns: int, real_time_factor: float) -> int:
    """A timer's wall-clock period: a simulation period at real-time factor r (sim = r wall)."""
    if real_time_factor <= 0:
        raise ValueError(f"real_time_factor must be positive, got {real_time_factor}")
    return max(1, round(sim_period_ns / real_time_factor))


def steps_due(wall_elapsed_ns: int, real_time_factor: float, step_ns: int) -> int:
    """How many plant steps of ``step_ns`` simulation time are due after ``wall_elapsed_ns``
    of wall time at real-time factor r: floor(r x wall / step)."""
    return int(wall_elapsed_ns * real_time_factor) // step_ns


def period_ns(rate_hz: float) -> int:
    """1 / rate in whole nanoseconds; ValueError if it is not whole (stamps are whole ns)."""
    if rate_hz <= 0:
        raise ValueError(f"a rate must be positive, got {rate_hz}")
    exact = 1e9 / rate_hz
    if not math.isfinite(exact):
        raise ValueError(f"1/{rate_hz:g} Hz is too long a period")
    ns = round(exact)
    if ns <= 0 or abs(ns - exact) > 1e-6 * exact:
        raise ValueError(f"1/{rate_hz:g} Hz is not a whole number of nanoseconds")
    return ns
