"""Points run as tasks on a Dask cluster: at most ``jobs`` at a time, a callback per
finished point, as rows come back (in the order they end).

A task whose worker dies is given to another worker by the scheduler (:mod:`.cluster`); if
that one dies too, the point is a failed row naming the last worker; the sweep goes on.
Ctrl-C (KeyboardInterrupt) sets the sweep's stop event: every running point stops its
engine's way (a reference run at its next progress step, ``binform run`` by SIGINT, closing
its bag) and comes back ``interrupted``, within STOP_WAIT_S; every point not started is
``interrupted`` too; a second Ctrl-C stops the wait.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from distributed import Client, Event, Future, as_completed
from distributed.scheduler import KilledWorker

from binform_sim.sweep.grid import Point
from binform_sim.sweep.jobs import STOP_GRACE_S, failed
from binform_sim.sweep.tasks import STOP_CHECK_S, PointTask, run_task

STOP_WAIT_S = STOP_GRACE_S + 2 * STOP_CHECK_S + 5.0


@dataclass
class Outcome:
    """Each point's row by grid index, and whether Ctrl-C cut the sweep short."""

    rows: dict[int, dict[str, Any]]
    interrupted: bool


def row_of(future: Future[Any]) -> dict[str, Any]:
    """A finished task's row; a failed row for a task the cluster could not finish."""
    try:
        row: dict[str, Any] = future.result()
    except KilledWorker as exc:
        return failed(
            f"its worker died while running it, on {exc.allowed_failures + 1} workers "
            f"(the last: {exc.last_worker.address})"
        )
    except Exception as exc:  # a lost task is a row, not the end of the sweep
        return failed(f"the cluster did not finish it: {type(exc).__name__}: {exc}")
    return row


def run_points(
    client: Client,
    points: list[Point],
    task_of: Callable[[Point], PointTask | dict[str, Any]],
    jobs: int,
    done: Callable[[Point, dict[str, Any]], None],
    stop_event: str,
    running: Callable[[int], None] = lambda count: None,
) -> Outcome:
    """Run ``points`` in grid order, ``jobs`` at a time. ``task_of`` gives a point's task,
    or its row at once for a point that cannot start; ``done(point, row)`` is called as
    each point ends, ``running(count)`` when the number of running points changes."""
    waiting = list(points)
    started: dict[Future[Any], Point] = {}
    rows: dict[int, dict[str, Any]] = {}
    finished = as_completed()

    def finish(point: Point, row: dict[str, Any]) -> None:
        rows[point.index] = row
        done(point, row)

    def submit() -> None:
        while waiting and len(started) < jobs:
            point = waiting.pop(0)
            task = task_of(point)
            if isinstance(task, dict):
                finish(point, task)
                continue
            future = client.submit(run_task, task, key=f"{stop_event}-{point.name}", pure=False)
            started[future] = point
            finished.add(future)
        running(len(started))

    try:
        submit()
        for future in finished:
            finish(started.pop(future), row_of(future))
            submit()
    except KeyboardInterrupt:
        _stop(client, stop_event, started, finish)
        for point in waiting:
            rows[point.index] = {"status": "interrupted", "error": "not run (Ctrl-C)"}
        return Outcome(rows, interrupted=True)
    return Outcome(rows, interrupted=False)


def _stop(
    client: Client,
    stop_event: str,
    started: dict[Future[Any], Point],
    finish: Callable[[Point, dict[str, Any]], None],
) -> None:
    """Ctrl-C: ask every running point to stop and take the rows they come back with."""
    Event(stop_event, client=client).set()
    deadline = time.monotonic() + STOP_WAIT_S
    for future, point in list(started.items()):
        row = None
        try:
            row = future.result(timeout=max(0.0, deadline - time.monotonic()))
        except KeyboardInterrupt:  # a second Ctrl-C: no more waiting
            deadline = 0.0
        except Exception:  # not back in time, or lost: interrupted all the same
            pass
        if row is None:
            future.cancel()
            row = {"status": "interrupted", "error": "stopped by Ctrl-C (no word from its worker)"}
        finish(point, row)
