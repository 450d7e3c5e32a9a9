"""The ROS_DOMAIN_ID of a run: given, or a free one that no other binform run here holds.

Locks are ``flock``'ed files in ``$BINFORM_LOCK_DIR`` (default /tmp/binform-domains), each
holding its holder's pid, held for the life of the run, so that two runs on one machine
never share a domain: a free domain is picked among those nobody holds, and an explicit
``--domain-id`` is refused while another run holds it, unless the holder is an ancestor of
this process (a test or a sweep that reserved the domain for the runs it starts).
"""

from __future__ import annotations

import fcntl
import os
import random
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

DOMAIN_LOCKS = Path(os.environ.get("BINFORM_LOCK_DIR", "/tmp/binform-domains"))
AUTO_DOMAINS = range(1, 102)


def domain_problem(requested: int | None) -> str | None:
    """Why ``requested`` cannot be a ROS_DOMAIN_ID (None: it can, or none was asked for)."""
    if requested is not None and not 0 <= requested <= 232:
        return f"--domain-id {requested} is outside 0..232"
    return None


def ancestors(pid: int) -> list[int]:
    """The parent, grandparent, ... of process ``pid`` (from /proc)."""
    out: list[int] = []
    while pid > 1:
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            break
        pid = int(stat.rsplit(")", 1)[1].split()[1])
        out.append(pid)
    return out


def _lock(domain: int) -> IO[str] | None:
    """The held lock of ``domain`` (its file, holding our pid), or None if another holds it."""
    DOMAIN_LOCKS.mkdir(parents=True, exist_ok=True)
    handle = open(DOMAIN_LOCKS / f"{domain}.lock", "a+")  # noqa: SIM115 - held for the run
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.close()
        return None
    handle.truncate(0)
    handle.write(f"{os.getpid()}\n")
    handle.flush()
    return handle


def holder(domain: int) -> int | None:
    """The pid written in ``domain``'s lock file (the run holding it, if it is held)."""
    try:
        return int((DOMAIN_LOCKS / f"{domain}.lock").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def reserved_for_us(domain: int) -> bool:
    """Whether ``domain``'s lock is held by an ancestor of this process (a test or a sweep
    that reserved the domain for the runs it starts, and answers for it)."""
    return holder(domain) in ancestors(os.getpid())


@contextmanager
def claimed_domain(requested: int | None = None) -> Iterator[int]:
    """The ROS_DOMAIN_ID of a run, held (flock) for the ``with`` block: ``requested`` if no
    other run holds it (RuntimeError naming the holder otherwise), or a free one in 1..101."""
    if requested is not None:
        problem = domain_problem(requested)
        if problem is not None:
            raise RuntimeError(problem)
        handle = _lock(requested)
        if handle is None and not reserved_for_us(requested):
            raise RuntimeError(
                f"ROS_DOMAIN_ID {requested} is in use by another binform run on this "
                f"machine (pid {holder(requested)}); choose another --domain-id, or leave "
                f"it out for a free one"
            )
        try:
            yield requested
        finally:
            if handle is not None:
                handle.close()
        return
    for domain in random.sample(AUTO_DOMAINS, len(AUTO_DOMAINS)):
        handle = _lock(domain)
        if handle is None:
            continue
        try:
            yield domain
        finally:
            handle.close()
        return
    raise RuntimeError("no free ROS_DOMAIN_ID in 1..101: every one is held by a binform run")
