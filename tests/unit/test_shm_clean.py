"""`binform shm clean` removes the /dev/shm files of Fast DDS participants that are gone
(no live process maps or holds them) and leaves every file in use alone."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

SHM = Path("/dev/shm")


@pytest.fixture
def shm_files():
    names = [f"fastrtps_binform_test_{os.getpid()}_{kind}" for kind in ("stale", "in_use")]
    paths = [SHM / name for name in names]
    for path in paths:
        path.write_bytes(b"\0" * 64)
    held = open(paths[1], "rb")  # noqa: SIM115 - a live holder, like a participant
    yield paths
    held.close()
    for path in paths:
        path.unlink(missing_ok=True)


def clean(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "binform_sim.cli", "shm", "clean", *args],
        capture_output=True,
        text=True,
        check=False,
    )


def test_shm_clean_removes_only_files_nobody_holds(shm_files):
    stale, in_use = shm_files
    dry = clean("--dry-run")
    assert dry.returncode == 0 and stale.name in dry.stdout and in_use.name not in dry.stdout
    assert stale.exists()
    done = clean()
    assert done.returncode == 0 and "removed" in done.stdout and stale.name in done.stdout
    assert not stale.exists() and in_use.exists()
