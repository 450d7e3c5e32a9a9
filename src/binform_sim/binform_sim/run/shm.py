"""Fast DDS shared-memory files in /dev/shm: which ones no live process uses any more.

Normal exits remove their own; a killed participant leaves its segments and port files
behind. ``binform run`` removes those its own nodes left, ``binform shm clean`` all of them
(what ``fastdds shm clean`` does; Fast DDS's tool is not on PyPI).
"""

from __future__ import annotations

import os
from collections.abc import Set
from pathlib import Path

SHM = Path("/dev/shm")


def fastdds_segments() -> set[str]:
    try:
        return {f for f in os.listdir(SHM) if f.startswith(("fastrtps_", "sem.fastrtps_"))}
    except OSError:
        return set()


def _mapped_shm() -> set[str]:
    """Names of /dev/shm files some live process has mapped or open."""
    used: set[str] = set()
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/maps") as maps:
                used.update(line.rsplit("/", 1)[-1].strip() for line in maps if "/dev/shm/" in line)
            used.update(
                os.path.basename(os.readlink(f"/proc/{pid}/fd/{fd}"))
                for fd in os.listdir(f"/proc/{pid}/fd")
            )
        except OSError:
            continue
    return used


def stale_segments(before: Set[str] = frozenset()) -> list[str]:
    """Fast DDS shared-memory files in /dev/shm, other than ``before``, that no live process
    maps or holds open: what a killed participant leaves behind."""
    return sorted(fastdds_segments() - before - _mapped_shm())


def remove_stale_segments(before: Set[str] = frozenset()) -> list[str]:
    """Remove :func:`stale_segments` (normal exits remove their own); the names removed."""
    removed = []
    for name in stale_segments(before):
        try:
            (SHM / name).unlink()
        except OSError:
            continue
        removed.append(name)
    return removed
