"""A sweep's progress: on a terminal a bar (points done of all, how many failed and are
running, the time left), elsewhere one line per finished point on stdout."""

from __future__ import annotations

import sys
from typing import Any

from tqdm import tqdm

from binform_sim.sweep.grid import Point


def point_line(point: Point, row: dict[str, Any]) -> str:
    """``ok, band 0.0593 m, 10000 steps in 4.1 s`` or the status and error of a point."""
    if row["status"] == "ok":
        return (
            f"{point.name}: ok, band {row['band']:.4g} m, {row['steps']} steps in "
            f"{row['wall_s']:.1f} s"
        )
    return f"{point.name}: {row['status']}: {row.get('error', '')}"


class Progress:
    """Counts the points as they end; ``total`` points, ``before`` of them done earlier
    (a resumed sweep)."""

    def __init__(self, total: int, before: int = 0, bar: bool | None = None) -> None:
        self.total, self.count, self.failed, self.now_running = total, before, 0, 0
        on_tty = sys.stderr.isatty() if bar is None else bar
        self._bar = (
            tqdm(total=total, initial=before, unit="point", file=sys.stderr, dynamic_ncols=True)
            if on_tty
            else None
        )

    def _show(self) -> None:
        if self._bar is not None:
            self._bar.set_postfix_str(f"{self.failed} failed, {self.now_running} running")

    def running(self, count: int) -> None:
        self.now_running = count
        self._show()

    def done(self, point: Point, row: dict[str, Any]) -> None:
        self.count += 1
        self.failed += row["status"] == "failed"
        if self._bar is None:
            print(f"[{self.count}/{self.total}] {point_line(point, row)}", flush=True)
            return
        if row["status"] != "ok":
            self._bar.write(point_line(point, row), file=sys.stderr)
        self._bar.update(1)
        self._show()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
