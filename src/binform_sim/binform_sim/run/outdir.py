"""The output folder of a run or a sweep: whether it can take this one's files (ROS-free)."""

from __future__ import annotations

import os
from pathlib import Path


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
