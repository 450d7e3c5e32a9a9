"""Points run in parallel: at most ``jobs`` at a time, a callback per finished point.

Ctrl-C (KeyboardInterrupt) stops every running point (its engine's way: a reference child is
terminated, ``binform run`` gets SIGINT and closes its bag) and marks it, and every point not
started, ``interrupted``; the results so far are returned with ``interrupted=True``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from binform_sim.sweep.grid import Point
from binform_sim.sweep.jobs import Job

POLL_S = 0.05


@dataclass
class Outcome:
    """Each point's row by grid index, and whether Ctrl-C cut the sweep short."""

    rows: dict[int, dict[str, Any]]
    interrupted: bool


def run_points(
    points: list[Point],
    start: Callable[[Point], Job | dict[str, Any]],
    jobs: int,
    done: Callable[[Point, dict[str, Any]], None],
) -> Outcome:
    """Run ``points`` in grid order, ``jobs`` at a time. ``start`` returns a running
    :class:`Job`, or a row at once for a point that cannot start; ``done(point, row)`` is
    called as each point ends (row gets its ``wall_s``: start to end, as the sweep saw it)."""
    waiting = list(points)
    running: dict[int, tuple[Point, Job, float]] = {}
    rows: dict[int, dict[str, Any]] = {}

    def finish(point: Point, row: dict[str, Any], began: float) -> None:
        row.setdefault("wall_s", time.monotonic() - began)
        rows[point.index] = row
        done(point, row)

    try:
        while waiting or running:
            while waiting and len(running) < jobs:
                point = waiting.pop(0)
                began = time.monotonic()
                started = start(point)
                if isinstance(started, dict):
                    finish(point, started, began)
                else:
                    running[point.index] = (point, started, began)
            for index, (point, job, began) in list(running.items()):
                row = job.poll()
                if row is not None:
                    del running[index]
                    finish(point, row, began)
            if running:
                time.sleep(POLL_S)
    except KeyboardInterrupt:
        for point, job, began in running.values():
            job.stop()
            rows[point.index] = {
                "status": "interrupted",
                "error": "stopped by Ctrl-C",
                "wall_s": time.monotonic() - began,
            }
        for point in waiting:
            rows[point.index] = {"status": "interrupted", "error": "not run (Ctrl-C)"}
        return Outcome(rows, interrupted=True)
    return Outcome(rows, interrupted=False)
