"""Helpers for the integration tests: the binform command line and shortened paper runs."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from conftest import PAPER


def binform(*args: str, check: bool = True, timeout: float = 600,
            **kwargs) -> subprocess.CompletedProcess:
    """Run the binform command line in a child process (inherits the test's environment)."""
    result = subprocess.run([sys.executable, "-m", "binform_sim.cli", *args],
                            capture_output=True, text=True, timeout=timeout,
                            env=dict(os.environ), **kwargs)
    if check and result.returncode != 0:
        raise AssertionError(f"binform {' '.join(args)} exited {result.returncode}:\n"
                             f"{result.stdout}\n{result.stderr}")
    return result


def shortened(name: str, tmp_path: Path, duration: float) -> Path:
    """config/paper/<name>.yaml with time.duration replaced."""
    import yaml

    doc = yaml.safe_load((PAPER / f"{name}.yaml").read_text())
    doc["time"]["duration"] = duration
    path = tmp_path / f"{name}_{duration:g}s.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path
