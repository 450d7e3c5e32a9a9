"""A run as tables, for a notebook or any tool that reads CSV or Parquet.

One table per signal of the run's trajectory (binform_sim.trajectory), wide: the first column
``t`` (simulation time in s, one row per sample), then one column per entity and axis, named
``agent_<i>.<axis>``, ``edge_<k>.<axis>`` or ``<axis>`` for signals of the whole team. Axes
are ``x``, ``y``, ``z`` for vectors in R^p and ``[j]`` for exosystem and internal-model
states (``agent_2[0]`` in the ``eta`` table); ``sent`` has one column per edge (``edge_3``).
NaN where an agent has no such state (e.g. a leader's eta). A signal with no column (theta
without disturbances) has no table.

:func:`open_run` is the Python entry: ``binform_sim.open_run(DIR)`` reads a run directory (a
bag or a reference run) once and gives its scenario, arrays, metrics and tables, as pandas
DataFrames (indexed by ``t``) if pandas is installed.
"""

from __future__ import annotations

import contextlib
import csv
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from binform_common import files
from binform_sim.analysis.metrics import compute_metrics
from binform_sim.analysis.runs import load_run
from binform_sim.run.summary import RunInfo
from binform_sim.scenario import Scenario
from binform_sim.trajectory import Trajectory

Columns = dict[str, NDArray[np.float64]]
FORMATS = ("csv", "parquet")

SIGNALS: dict[str, tuple[str, str, str]] = {
    # signal: (entities, axes, what it is)
    "x": ("agent", "space", "positions x_i"),
    "xi": ("agent", "space", "velocity errors xi_i (eq. a5)"),
    "u": ("agent", "space", "force commands u_i = u^_i - d^_i"),
    "u_hat": ("agent", "space", "formation inputs u^_i (eq. b1)"),
    "v_r": ("agent", "space", "reference velocities v^r_i the agents use"),
    "d": ("agent", "space", "disturbances d_i"),
    "d_hat": ("agent", "space", "disturbance estimates d^_i"),
    "xi_hat": ("agent", "space", "observer estimates xi^_i (Sec. 5)"),
    "eta": ("agent", "state", "followers' internal-model states eta_i (eq. imv)"),
    "theta": ("agent", "state", "disturbance internal-model states theta_i"),
    "w_d": ("agent", "state", "disturbance exosystem states w^d_i"),
    "z_error": ("edge", "space", "edge errors z~_k = z_k - z*_k"),
    "signs": ("edge", "space", "signs the agents used, per edge"),
    "sent": ("edge", "one", "1 where edge k's step delivered a sample, 0 a hold marker"),
    "v_star": ("team", "space", "the reference velocity v*"),
    "w_v": ("team", "state", "the reference exosystem state w^v"),
}
_SPACE = ("x", "y", "z")


def _axes(kind: str, size: int) -> list[str]:
    if kind == "one":
        return [""]
    return list(_SPACE[:size]) if kind == "space" else [f"[{j}]" for j in range(size)]


def table(traj: Trajectory, signal: str) -> Columns:
    """The wide table of one signal: ``t`` then a column per entity and axis."""
    if signal not in SIGNALS:
        raise KeyError(f"no signal {signal!r}: use one of {', '.join(SIGNALS)}")
    entities, kind, _ = SIGNALS[signal]
    values = np.asarray(getattr(traj, signal), dtype=np.float64)
    columns: Columns = {"t": np.asarray(traj.t, dtype=np.float64)}
    if entities == "team":
        values = values[:, None]  # one entity, no name
    elif kind == "one":
        values = values[:, :, None]
    for e in range(values.shape[1]):
        name = "" if entities == "team" else f"{entities}_{e + 1}"
        for a, axis in enumerate(_axes(kind, values.shape[2])):
            sep = "." if name and axis and not axis.startswith("[") else ""
            columns[f"{name}{sep}{axis}"] = values[:, e, a]
    return columns


def tables(traj: Trajectory, signals: Sequence[str] | None = None) -> dict[str, Columns]:
    """Every signal's table (or those named), leaving out signals with no column."""
    chosen = list(SIGNALS) if signals is None else list(signals)
    return {s: t for s in chosen if len(t := table(traj, s)) > 1}


def write_csv(path: Path, columns: Columns) -> None:
    """A header of column names, then one row per sample; numbers round-trip (17 digits)."""
    names = list(columns)
    rows = np.column_stack([columns[n] for n in names])
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(names)
        writer.writerows([repr(float(v)) for v in row] for row in rows)


def write_parquet(path: Path, columns: Columns) -> None:
    """One Parquet file (pyarrow), the columns as float64."""
    import pyarrow as pa  # noqa: PLC0415 - an optional dependency, only for this format
    import pyarrow.parquet as pq  # noqa: PLC0415

    pq.write_table(pa.table(columns), path)


@dataclass
class Run:
    """A run directory read back (:func:`open_run`)."""

    run_dir: Path
    source: str  # "bag" (binform run) or "reference" (binform reference)
    scenario: Scenario
    trajectory: Trajectory
    run_info: RunInfo | None  # what run.json (or metrics.json's run) says of the run
    _metrics: dict[str, Any] | None = field(default=None, repr=False)

    @property
    def signals(self) -> list[str]:
        """The signals that have a table in this run."""
        return list(tables(self.trajectory))

    @property
    def metrics(self) -> dict[str, Any]:
        """The run's metrics (binform_sim.analysis.metrics), computed from its arrays."""
        if self._metrics is None:
            self._metrics = compute_metrics(self.trajectory)
        return self._metrics

    def table(self, signal: str) -> Columns:
        return table(self.trajectory, signal)

    def to_pandas(self, signal: str) -> Any:
        """One signal's table as a pandas DataFrame indexed by ``t`` (needs pandas)."""
        try:
            import pandas as pd  # noqa: PLC0415 - optional: only this method needs it
        except ImportError:
            raise ImportError("Run.to_pandas needs pandas: pip install pandas") from None
        columns = self.table(signal)
        return pd.DataFrame(columns).set_index("t")

    def export(
        self, out: Path, fmt: str = "csv", signals: Sequence[str] | None = None
    ) -> list[Path]:
        """One file per signal, ``out/<signal>.<fmt>``; the paths written. Each file is
        written whole or not at all; on an OSError (a full disk) the tables this export
        wrote are removed again (and ``out``, if it made it), and the error names the file."""
        if fmt not in FORMATS:
            raise ValueError(f"format {fmt!r}: use one of {', '.join(FORMATS)}")
        made = not out.exists()
        write = write_csv if fmt == "csv" else write_parquet
        written: list[Path] = []
        try:
            out.mkdir(parents=True, exist_ok=True)
            for signal, columns in tables(self.trajectory, signals).items():
                path = out / f"{signal}.{fmt}"
                with files.replaced(path) as temporary:
                    write(temporary, columns)
                written.append(path)
        except OSError:
            files.remove_all(written)
            if made:
                with contextlib.suppress(OSError):
                    out.rmdir()
            raise
        return written


def open_run(run_dir: str | Path) -> Run:
    """A run directory (``binform run``'s bag, or ``binform reference``'s files) read once.
    AnalysisError (binform_sim.analysis.runs) if it holds no run."""
    loaded = load_run(Path(run_dir))
    return Run(loaded.run_dir, loaded.source, loaded.scenario, loaded.trajectory, loaded.run_info)
