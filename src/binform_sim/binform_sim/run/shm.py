"""Fast DDS shared-memory files in /dev/shm: which ones no live process uses any more.

Normal exits remove their own; a killed participant leaves its segments and port files
behind. ``binform run`` removes those its own processes used (:class:`SegmentUse`: files
another user's participants left meanwhile are theirs), ``binform shm clean`` all of them
(what ``fastdds shm clean`` does; Fast DDS's tool is not on PyPI).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Set
from pathlib import Path

SHM = Path("/dev/shm")
FASTDDS_PREFIXES = ("fastrtps_", "sem.fastrtps_")


def fastdds_segments() -> set[str]:
    try:
        return {f for f in os.listdir(SHM) if f.startswith(FASTDDS_PREFIXES)}
    except OSError:
        return set()


def _all_pids() -> list[int]:
    return [int(pid) for pid in os.listdir("/proc") if pid.isdigit()]


def shm_in_use(pids: Iterable[int]) -> set[str]:
    """Names of the /dev/shm files these processes have mapped or open."""
    used: set[str] = set()
    for pid in pids:
        try:
            with open(f"/proc/{pid}/maps") as maps:
                used.update(line.rsplit("/", 1)[-1].strip() for line in maps if "/dev/shm/" in line)
            for fd in os.listdir(f"/proc/{pid}/fd"):
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
                if target.startswith("/dev/shm/"):
                    used.add(os.path.basename(target))
        except OSError:
            continue
    return used


def descendants(root: int) -> list[int]:
    """The live processes started, directly or not, by process ``root``."""
    children: dict[int, list[int]] = {}
    for pid in _all_pids():
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            continue
        parent = int(stat.rsplit(")", 1)[1].split()[1])  # the name in (...) may hold spaces
        children.setdefault(parent, []).append(pid)
    found, todo = [], list(children.get(root, []))
    while todo:
        pid = todo.pop()
        found.append(pid)
        todo.extend(children.get(pid, []))
    return found


def family(name: str) -> set[str]:
    """A Fast DDS file's name and its companions: a segment or port ``fastrtps_X`` comes with
    ``fastrtps_X_el`` and the named mutex ``sem.fastrtps_X_mutex``, which a participant maps
    only while it locks them (a sample of what it maps may miss them)."""
    base = name.removeprefix("sem.").removesuffix("_mutex").removesuffix("_el")
    return {base, f"{base}_el", f"sem.{base}_mutex"}


class SegmentUse:
    """The Fast DDS files that process ``root`` (this one by default) and the processes it
    started have used, with their companions (:func:`family`), sampled at most every
    ``period_s``: a participant maps its files as long as it lives, so these are what a
    participant of ``root``'s may have left."""

    def __init__(self, root: int | None = None, period_s: float = 0.25) -> None:
        self.root = os.getpid() if root is None else root
        self.period_s = period_s
        self.seen: set[str] = set()
        self._due = 0.0

    def sample(self, now: float) -> None:
        if now < self._due:
            return
        self._due = now + self.period_s
        used = shm_in_use([self.root, *descendants(self.root)])
        for name in used:
            if name.startswith(FASTDDS_PREFIXES) and name not in self.seen:
                self.seen |= family(name)


def stale_segments(within: Set[str] | None = None) -> list[str]:
    """Fast DDS shared-memory files in /dev/shm (only those named in ``within``, if given)
    that no live process maps or holds open: what a killed participant leaves behind."""
    present = fastdds_segments()
    if within is not None:
        present &= within
    return sorted(present - shm_in_use(_all_pids())) if present else []


def remove_stale_segments(within: Set[str] | None = None) -> list[str]:
    """Remove :func:`stale_segments` (normal exits remove their own); the names removed."""
    removed = []
    for name in stale_segments(within):
        try:
            (SHM / name).unlink()
        except OSError:
            continue
        removed.append(name)
    return removed
