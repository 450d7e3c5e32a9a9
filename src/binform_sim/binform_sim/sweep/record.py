"""A sweep's files while it runs: each point's row as it arrives into ``sweep.json`` (what
``--resume`` reads), ``sweep.csv`` (points not yet run: ``pending``) and ``sweep.md`` (tables
and slopes so far, no plots), rewritten at most every WRITE_EVERY_S. A file that cannot be
written is said once on stderr; the sweep goes on (the rows are still in memory)."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from binform_common import files
from binform_sim.sweep import state
from binform_sim.sweep.grid import Point
from binform_sim.sweep.table import fit_slopes, rows_of, to_csv, to_markdown

WRITE_EVERY_S = 1.0
PENDING = {"status": "pending"}


class SweepRecord:
    """The rows by grid index (``kept``: those of an earlier run, for --resume)."""

    def __init__(
        self,
        out: Path,
        title: str,
        sweep: dict[str, Any],
        points: list[Point],
        paths: list[str],
        kept: dict[int, dict[str, Any]],
    ) -> None:
        self.out, self.title, self.sweep = out, title, sweep
        self.points, self.paths = points, paths
        self.results = dict(kept)
        self._written = 0.0
        self._failed = False

    def add(self, point: Point, row: dict[str, Any]) -> None:
        """A finished point's row; its run dir named as this host sees it (``host:path``
        when the worker's filesystem is not this one's)."""
        if (self.out / "runs" / point.name).is_dir():
            row["run_dir"] = f"runs/{point.name}"
        elif "host" in row:
            row["run_dir"] = f"{row['host']}:{self.out.resolve() / 'runs' / point.name}"
        self.results[point.index] = row
        self.save()

    def update(self, rows: dict[int, dict[str, Any]]) -> None:
        self.results.update(rows)

    def rows(self) -> list[dict[str, Any]]:
        return rows_of(self.points, self.results)

    def save(self, final: bool = False) -> None:
        """sweep.json and sweep.csv; sweep.md too unless ``final`` (the caller writes it
        whole, with the plots)."""
        if not final and time.monotonic() - self._written < WRITE_EVERY_S:
            return
        self._written = time.monotonic()
        by_name = {p.name: self.results[p.index] for p in self.points if p.index in self.results}
        pending = rows_of(self.points, self.results, PENDING)
        try:
            state.write(self.out, self.sweep, by_name)
            files.write_text(self.out / "sweep.csv", to_csv(self.paths, pending))
            if not final:
                fits = fit_slopes(self.paths, pending)
                md = to_markdown(f"{self.title} (running)", [], self.paths, pending, fits, [])
                files.write_text(self.out / "sweep.md", md)
        except OSError as exc:
            if not self._failed:
                print(
                    f"warning: cannot write {exc.filename or self.out}: {exc.strerror}; "
                    "the sweep goes on",
                    file=sys.stderr,
                )
            self._failed = True
