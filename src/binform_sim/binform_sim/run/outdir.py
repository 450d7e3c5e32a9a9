"""The output folder of a run or a sweep: whether it can take this one's files, and the
earlier one's files removed for --overwrite (ROS-free)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from binform_common import files


def out_problem(out: Path, held: list[str], kind: str, overwrite: bool) -> str | None:
    """Why ``out`` cannot take this ``kind`` ("run", "sweep") whose files of an earlier one
    it already ``held``; checked before anything is written."""
    if out.exists() and not out.is_dir():
        return f"--out {out} is a file, not a directory; choose a directory"
    if held and not overwrite:
        return (
            f"--out {out} already holds a {kind} ({', '.join(held)}); choose another --out "
            f"or pass --overwrite to replace it"
        )
    existing = out
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK | os.X_OK):
        return f"--out {out}: cannot write in {existing} (read-only or not permitted)"
    return None


# Disk space taken at a run's start for its run.json, given back just before it is
# written: a disk the bag filled still takes run.json (binform_common.files.reserve).
RESERVE = ".run.json.reserve"
RUN_FILES = (
    "bag",
    "params",
    "logs",
    "figures",
    "run.json",
    "metrics.json",
    "report.md",
    "scenario.yaml",
    "trajectory.npz",
)  # what a run writes into its --out


def run_out_problem(out: Path, overwrite: bool) -> str | None:
    """Why ``out`` cannot take this run's files (checked before anything is written)."""
    held = sorted(name for name in RUN_FILES if (out / name).exists())
    return out_problem(out, held, "run", overwrite)


def clear(out: Path, names: list[Path]) -> None:
    """--overwrite: the earlier run's or sweep's files and folders ``names``, nothing else."""
    for old in names:
        if old.is_dir():
            shutil.rmtree(old)
        elif old.exists():
            old.unlink()


def prepare_out(out: Path, scenario_text: str) -> None:
    """--overwrite: remove the earlier run's files (nothing else); DIR/scenario.yaml."""
    clear(out, [out / name for name in (*RUN_FILES, RESERVE)])
    out.mkdir(parents=True, exist_ok=True)
    files.write_text(out / "scenario.yaml", scenario_text)
