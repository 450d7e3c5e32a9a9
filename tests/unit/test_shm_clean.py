"""`binform shm clean` removes the /dev/shm files of Fast DDS participants that are gone
(no live process maps or holds them) and leaves every file in use alone."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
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


HOLD = "import sys, time; f = open(sys.argv[1], 'rb'); print('holding', flush=True); time.sleep(60)"


def test_a_run_removes_only_what_its_own_processes_used():
    """What ``binform run`` does at its end (run.launcher): the files its processes mapped or
    held and nobody holds now go; a file another user's process held meanwhile stays, though
    it is as stale at the end (the suite's own test files were taken so once)."""
    from binform_sim.run.shm import SegmentUse, remove_stale_segments

    ours, theirs = (
        SHM / f"fastrtps_binform_test_{os.getpid()}_{who}" for who in ("ours", "theirs")
    )
    for path in (ours, theirs):
        path.write_bytes(b"\0" * 64)
    child = subprocess.Popen([sys.executable, "-c", HOLD, str(ours)], stdout=subprocess.PIPE)
    # an orphan (its shell exits at once): not started by this process, like another user's
    shell = f'{sys.executable} -c "{HOLD}" {theirs} > /dev/null 2>&1 & echo $!'
    other = int(subprocess.run(["sh", "-c", shell], capture_output=True, text=True).stdout)
    try:
        assert child.stdout is not None and child.stdout.readline() == b"holding\n"
        use = SegmentUse(period_s=0.0)
        deadline = time.monotonic() + 10
        while ours.name not in use.seen and time.monotonic() < deadline:
            use.sample(time.monotonic())
        assert ours.name in use.seen and theirs.name not in use.seen
        # with its companions, which a participant maps only while it locks them
        assert {f"{ours.name}_el", f"sem.{ours.name}_mutex"} <= use.seen
    finally:
        child.kill()
        child.wait()
        os.kill(other, signal.SIGKILL)
    try:
        assert remove_stale_segments(within=use.seen) == [ours.name]
        assert not ours.exists() and theirs.exists()
    finally:
        for path in (ours, theirs):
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
