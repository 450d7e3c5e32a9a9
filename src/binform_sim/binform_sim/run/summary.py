"""A run's run.json, written whole or not at all."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any


def write_atomically(path: Path, text: str) -> None:
    """``text`` into ``path`` whole or not at all (a temporary file, then a rename)."""
    temporary = path.with_name(f".{path.name}.tmp")
    try:
        temporary.write_text(text)
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def save_summary(out: Path, summary: dict[str, Any]) -> bool:
    """DIR/run.json, whole or not at all; False (and one line) if it cannot be written."""
    try:
        write_atomically(out / "run.json", json.dumps(summary, indent=2) + "\n")
    except OSError as exc:
        print(f"error: cannot write {out / 'run.json'}: {exc.strerror}", file=sys.stderr)
        return False
    return True
