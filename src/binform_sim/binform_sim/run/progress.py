"""Progress of a long run on stderr: simulated time, steps/s and ETA (tqdm)."""

from __future__ import annotations

import sys
from types import TracebackType

from tqdm import tqdm

from binform_sim.scenario import Scenario


class Progress:
    """``update(k, total)`` with the current step; shows simulated seconds."""

    def __init__(self, steps: int, dt: float, quiet: bool = False, label: str = "sim") -> None:
        self._dt = dt
        self._bar = tqdm(
            total=steps,
            unit="step",
            desc=label,
            file=sys.stderr,
            disable=quiet or None,
            dynamic_ncols=True,
            mininterval=0.5,
        )

    def update(self, k: int, total: int) -> None:
        self._bar.update(k - self._bar.n)
        self._bar.set_postfix_str(f"t={k * self._dt:.3f}/{total * self._dt:g} s", refresh=False)

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self._bar.close()


def progress_steps(scenario: Scenario, mode: str) -> tuple[int, float]:
    """The progress bar's steps and step length: the plant's, in either mode (a run of K
    steps shows K, and T = K dt, though the plant publishes K + 1 samples)."""
    if mode != "realtime":
        return scenario.steps, scenario.dt
    rates = scenario.rates
    return rates.plant_steps(scenario.duration), 1.0 / rates.plant_rate_hz
