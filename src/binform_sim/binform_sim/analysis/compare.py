"""Several runs side by side: a table of key metrics and an overlay of the formation error.

Typical use is a sweep (dt, delays, noise) of one scenario: ``binform compare A B C --out D``
prints the table and writes D/compare.md, D/compare.csv and D/formation_error_overlay.png.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from binform_common import files
from binform_sim.analysis.metrics import compute_metrics, formation_error, messages_per_second
from binform_sim.analysis.plotting import DPI, upper_envelope
from binform_sim.analysis.runs import load_run

COLUMNS: list[tuple[str, str]] = [
    ("run", "run"),
    ("scenario", "scenario"),
    ("variant", "controller"),
    ("dt", "dt (s)"),
    ("duration", "T (s)"),
    ("tail_max_z", "tail max |z~| (m)"),
    ("tail_rms_z", "tail rms |z~| (m)"),
    ("settling_time", "settles (s)"),
    ("tail_max_xi", "tail max |xi| (m/s)"),
    ("tail_max_vr", "tail max |v^r - v*| (m/s)"),
    ("tail_max_theta", "tail max |theta~|"),
    ("switches_per_s", "tail switches/edge/s"),
    ("samples_per_s", "samples/edge/s"),
    ("wall_time_s", "wall (s)"),
    ("steps_per_s", "steps/s"),
]


@dataclass
class Comparison:
    """The rows (one per run, keys of COLUMNS), the markdown table, and files written."""

    rows: list[dict[str, Any]]
    markdown: str
    files: list[Path] = field(default_factory=list)


def _tail(summary: dict[str, float] | None) -> float | None:
    return None if summary is None else summary["tail_max"]


def _label(run_dir: Path, taken: set[str]) -> str:
    """The directory name, or parent/name where two runs share a name."""
    name = run_dir.name or str(run_dir)
    if name in taken:
        name = f"{run_dir.parent.name}/{name}"
    taken.add(name)
    return name


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def to_markdown(rows: list[dict[str, Any]]) -> str:
    head = "| " + " | ".join(title.replace("|", "\\|") for _, title in COLUMNS) + " |"
    rule = "| " + " | ".join("---" for _ in COLUMNS) + " |"
    body = ["| " + " | ".join(_cell(r[key]) for key, _ in COLUMNS) + " |" for r in rows]
    return "\n".join([head, rule, *body]) + "\n"


def to_csv(rows: list[dict[str, Any]]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([key for key, _ in COLUMNS])
    writer.writerows([["" if r[key] is None else r[key] for key, _ in COLUMNS] for r in rows])
    return buf.getvalue()


def _overlay(
    curves: list[tuple[str, np.ndarray, np.ndarray]], tolerance: float, path: Path
) -> Path:
    """The formation error norm of every run on one log-scale plot (per-bucket maxima)."""

    fig = Figure(figsize=(11, 5))
    ax = fig.add_subplot()
    for n, (label, t, e) in enumerate(curves):
        te, ye = upper_envelope(t, np.where(e > 0, e, np.nan))
        ax.semilogy(te, ye, color=f"C{n % 10}", lw=1.0, label=label)
    ax.axhline(tolerance, color="k", ls="--", lw=1, label=f"tolerance {tolerance:g} m")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(r"$\max_k |\tilde z_k|$ (m)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(
        "Formation error norm of each run (log scale; upper envelope of the sampled band)",
        fontsize=10,
    )
    fig.subplots_adjust(left=0.08, right=0.97, bottom=0.11, top=0.91)
    path.parent.mkdir(parents=True, exist_ok=True)
    with files.replaced(path) as temporary:
        fig.savefig(temporary, dpi=DPI)
    return path


def compare_runs(dirs: list[Path], out: Path | None = None, tolerance: float = 0.05) -> Comparison:
    """Key metrics of each run (one row per directory, in the given order) and, with
    ``out``, compare.md, compare.csv and formation_error_overlay.png in ``out``."""
    rows: list[dict[str, Any]] = []
    curves: list[tuple[str, np.ndarray, np.ndarray]] = []
    taken: set[str] = set()
    for run_dir in map(Path, dirs):
        loaded = load_run(run_dir)
        s, traj, info = loaded.scenario, loaded.trajectory, loaded.run_info
        m = compute_metrics(traj, tolerance=tolerance)
        label = _label(run_dir, taken)
        sw = m["sign_switches"]["tail_per_edge_per_second"]
        rows.append(
            {
                "run": label,
                "scenario": s.name,
                "variant": s.variant,
                "dt": s.dt,
                "duration": s.duration,
                "tail_max_z": m["formation_error"]["tail_max"],
                "tail_rms_z": m["formation_error"]["tail_rms"],
                "settling_time": m["formation_error"]["settling_time"],
                "tail_max_xi": _tail(m["xi"]),
                "tail_max_vr": _tail(m["reference_velocity_error"]),
                "tail_max_theta": _tail(m["theta_error"]) if any(s.disturbances) else None,
                "switches_per_s": float(np.mean(sw)) if sw else None,
                "samples_per_s": float(np.mean(messages_per_second(traj))),
                "wall_time_s": info.wall_time_s if info else None,
                "steps_per_s": info.steps_per_s if info else None,
            }
        )
        curves.append((f"{label} (dt = {s.dt:g} s)", traj.t, formation_error(traj.z_error)))
        del loaded, traj  # one full trajectory in memory at a time
    result = Comparison(rows, to_markdown(rows))
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        files.write_text(out / "compare.md", result.markdown)
        files.write_text(out / "compare.csv", to_csv(rows))
        result.files = [
            out / "compare.md",
            out / "compare.csv",
            _overlay(curves, tolerance, out / "formation_error_overlay.png"),
        ]
    return result
