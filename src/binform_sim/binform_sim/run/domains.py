"""The ROS_DOMAIN_ID of a run: given, or a free one that no other binform run here holds.

Locks are ``flock``'ed files in ``$BINFORM_LOCK_DIR`` (default /tmp/binform-domains), held
for the life of the run, so that two runs on one machine never share a domain by accident.
"""

from __future__ import annotations

import fcntl
import os
import random
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

DOMAIN_LOCKS = Path(os.environ.get("BINFORM_LOCK_DIR", "/tmp/binform-domains"))


def domain_problem(requested: int | None) -> str | None:
    """Why ``requested`` cannot be a ROS_DOMAIN_ID (None: it can, or none was asked for)."""
    if requested is not None and not 0 <= requested <= 232:
        return f"--domain-id {requested} is outside 0..232"
    return None


@contextmanager
def claimed_domain(requested: int | None = None) -> Iterator[int]:
    """The ROS_DOMAIN_ID of a run: ``requested`` as given (the caller answers for it), or
    a free one in 1..101 that no other binform run on this machine holds (flock'ed for the
    duration of the ``with`` block)."""
    if requested is not None:
        problem = domain_problem(requested)
        if problem is not None:
            raise RuntimeError(problem)
        yield requested
        return
    DOMAIN_LOCKS.mkdir(parents=True, exist_ok=True)
    for domain in random.sample(range(1, 102), 101):
        handle = open(DOMAIN_LOCKS / f"{domain}.lock", "w")  # noqa: SIM115 - held for the run
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        try:
            yield domain
        finally:
            handle.close()
        return
    raise RuntimeError("no free ROS_DOMAIN_ID in 1..101: every one is held by a binform run")
