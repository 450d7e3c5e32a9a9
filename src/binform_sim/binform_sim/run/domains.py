"""The ROS_DOMAIN_ID of a run: given, or a free one that no other binform run here holds.

Locks are ``flock``'ed files in ``$BINFORM_LOCK_DIR`` (default /tmp/binform-domains), each
holding its holder's pid, held for the life of the run, so that two runs on one machine
never share a domain's names: a free domain is picked among those nobody holds in any
namespace, and an explicit ``--domain-id`` is refused while another run holds it in the same
namespace, unless the holder is an ancestor of this process (a test or a sweep that reserved
the domain for the runs it starts). Runs in two namespaces (``--namespace``) share a domain:
``D.lock`` is the root namespace's, ``D@team_a.lock`` /team_a's, ``D@lab.team_a.lock``
/lab/team_a's.
"""

from __future__ import annotations

import fcntl
import os
import random
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from binform_common.topics import full_namespace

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


def lock_file(domain: int, namespace: str = "/") -> Path:
    """The lock of ``domain`` in ``namespace`` (a ROS namespace: '/' or '/team_a')."""
    inner = namespace.strip("/").replace("/", ".")
    return DOMAIN_LOCKS / (f"{domain}@{inner}.lock" if inner else f"{domain}.lock")


def _lock(domain: int, namespace: str = "/") -> IO[str] | None:
    """The held lock of ``domain`` in ``namespace`` (its file, holding our pid), or None if
    another holds it."""
    DOMAIN_LOCKS.mkdir(parents=True, exist_ok=True)
    handle = open(lock_file(domain, namespace), "a+")  # noqa: SIM115 - held for the run
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.close()
        return None
    handle.truncate(0)
    handle.write(f"{os.getpid()}\n")
    handle.flush()
    return handle


def _held(path: Path) -> bool:
    """Whether a run holds the lock ``path`` now (its file may outlive its holder)."""
    try:
        with open(path) as handle:
            try:
                fcntl.flock(handle, fcntl.LOCK_SH | fcntl.LOCK_NB)
            except BlockingIOError:
                return True
    except FileNotFoundError:
        pass
    return False


def held_in_any_namespace(domain: int) -> bool:
    """Whether a run holds ``domain`` in some namespace other than the root."""
    return any(_held(path) for path in DOMAIN_LOCKS.glob(f"{domain}@*.lock"))


def holder(domain: int, namespace: str = "/") -> int | None:
    """The pid of the run holding ``domain``'s lock in ``namespace`` (None: nobody holds it)."""
    path = lock_file(domain, namespace)
    if not _held(path):
        return None
    try:
        return int(path.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def reserved_for_us(domain: int, namespace: str = "/") -> bool:
    """Whether ``domain``'s lock (in the root namespace, or ``namespace``'s) is held by an
    ancestor of this process (a test or a sweep that reserved the domain for the runs it
    starts, and answers for it)."""
    mine = ancestors(os.getpid())
    return holder(domain) in mine or holder(domain, namespace) in mine


@contextmanager
def claimed_domain(requested: int | None = None, namespace: str = "/") -> Iterator[int]:
    """The ROS_DOMAIN_ID of a run, held (flock) for the ``with`` block: ``requested`` if no
    other run holds it in ``namespace`` (RuntimeError naming the holder otherwise), or a
    free one in 1..101 (held by no run in any namespace)."""
    namespace = full_namespace(namespace)
    if requested is not None:
        problem = domain_problem(requested)
        if problem is not None:
            raise RuntimeError(problem)
        handle = _lock(requested, namespace)
        # held: by an ancestor that reserved it for us, or refused (in a namespace, an
        # ancestor's reservation of the whole domain does not cover another run's namespace)
        if handle is None and holder(requested, namespace) not in ancestors(os.getpid()):
            where = "" if namespace.strip("/") == "" else f" in namespace {namespace}"
            raise RuntimeError(
                f"ROS_DOMAIN_ID {requested} is in use{where} by another binform run on this "
                f"machine (pid {holder(requested, namespace)}); choose another --domain-id "
                f"or --namespace, or leave --domain-id out for a free one"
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
        if held_in_any_namespace(domain):
            handle.close()
            continue
        try:
            yield domain
        finally:
            handle.close()
        return
    raise RuntimeError("no free ROS_DOMAIN_ID in 1..101: every one is held by a binform run")
