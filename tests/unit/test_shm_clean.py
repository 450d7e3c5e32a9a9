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
    dry = clean("--dry-run", "-v")
    assert dry.returncode == 0 and stale.name in dry.stdout and in_use.name not in dry.stdout
    assert stale.exists()
    done = clean("-v")
    assert done.returncode == 0 and "removed" in done.stdout and stale.name in done.stdout
    assert not stale.exists() and in_use.exists()


def test_shm_clean_prints_a_count_and_a_few_names_unless_verbose():
    paths = [SHM / f"fastrtps_binform_test_{os.getpid()}_many_{k}" for k in range(6)]
    for path in paths:
        path.write_bytes(b"\0" * 64)
    try:
        short = clean("--dry-run")
        named = [p.name for p in paths if p.name in short.stdout]
        assert short.returncode == 0 and "would remove" in short.stdout
        assert len(named) <= 3 and "more (-v names all)" in short.stdout
        verbose = clean("--dry-run", "-v")
        assert all(p.name in verbose.stdout for p in paths) and "more" not in verbose.stdout
    finally:
        for path in paths:
            path.unlink(missing_ok=True)


def test_version_and_every_help_has_an_example():
    from binform_sim.cli import build_parser

    result = subprocess.run(
        [sys.executable, "-m", "binform_sim.cli", "--version"], capture_output=True, text=True
    )
    assert result.returncode == 0 and result.stdout.startswith("binform 0.")
    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices
    for name, sub in commands.items():
        assert "example: binform" in sub.format_help(), name
