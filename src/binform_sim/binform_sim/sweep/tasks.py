"""A point as a Dask task: what travels to a worker (:class:`PointTask`), what comes back
(the row, a dict of plain values), and the stop the sweep asks for (a Dask ``Event`` named
after the sweep, looked at every STOP_CHECK_S while the point runs)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from distributed import Event

from binform_sim.sweep.jobs import run_point

STOP_CHECK_S = 0.5


@dataclass(frozen=True)
class PointTask:
    """One point: the engine, its scenario document, the sweep's output directory (an
    absolute path, the same on every host of a cluster with a shared filesystem), the
    point's name, and what the engine needs."""

    engine: str
    doc: Any
    out: str
    name: str
    tolerance: float
    options: tuple[str, ...]
    stop_event: str


class StopFlag:
    """``stopped()``: whether the sweep's stop event is set, asked of the scheduler at most
    every STOP_CHECK_S (a scheduler that does not answer counts as no stop: a worker whose
    cluster went away is ended by its nanny)."""

    def __init__(self, name: str) -> None:
        self._name = name
        self._next = 0.0
        self._set = False

    def __call__(self) -> bool:
        now = time.monotonic()
        if not self._set and now >= self._next:
            self._next = now + STOP_CHECK_S
            try:
                self._set = bool(Event(self._name).is_set())
            except Exception:  # see the class docstring
                self._set = False
        return self._set


def run_task(task: PointTask) -> dict[str, Any]:
    """Runs on a worker: the point's row."""
    return run_point(
        task.engine,
        task.doc,
        Path(task.out),
        task.name,
        task.tolerance,
        list(task.options),
        StopFlag(task.stop_event),
    )
