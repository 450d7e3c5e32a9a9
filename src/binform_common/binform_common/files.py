"""Files written whole or not at all, and the one line a write that failed is told in
(ROS-free).

Every file binform writes that a reader takes as a result (run.json, metrics.json, report.md,
figures, tables, animations, a sweep's tables) is written to a hidden temporary name in its
own directory and renamed over its name once whole (:func:`replaced`, :func:`write_text`): a
full disk leaves the earlier file or none, never a cut one. An OSError out of them names the
file asked for, not the temporary one. :func:`cannot_write` is the line a command prints
(docs/reference/faults.md, "A full disk")."""

from __future__ import annotations

import errno
import os
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

# The errors of a disk that takes no more (full, over quota, read-only, forbidden).
DISK_ERRORS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM})
# What a full disk (or quota) costs to get over.
FULL = frozenset({errno.ENOSPC, errno.EDQUOT})
# The errors only a write meets (a read is never refused for them).
WRITE_REFUSED = FULL | {errno.EROFS}


def temporary_name(path: Path) -> Path:
    """The hidden name ``path`` is written under until it is whole: ``.NAME.tmp.SUFFIX``
    beside it (the suffix kept, so that a writer that goes by it picks the same format)."""
    return path.with_name(f".{path.stem}.tmp{path.suffix}")


def is_disk_error(exc: BaseException, *, writes_only: bool = False) -> bool:
    """Whether ``exc`` is a write the disk refused (full, quota, read-only, forbidden; with
    ``writes_only``, the errors only a write meets: full, quota, read-only)."""
    refused = WRITE_REFUSED if writes_only else DISK_ERRORS
    return isinstance(exc, OSError) and exc.errno in refused


def naming(exc: OSError, path: Path) -> OSError:
    """``exc`` (of the same type) with ``path`` as its file name."""
    if exc.errno is None:
        return exc
    renamed = type(exc)(exc.errno, exc.strerror, str(path))
    renamed.__traceback__ = exc.__traceback__
    return renamed


@contextmanager
def replaced(path: Path | str) -> Iterator[Path]:
    """A temporary path to write ``path``'s new content to; renamed over ``path`` when the
    block ends without an error, removed when it raises. An OSError names ``path``."""
    path = Path(path)
    temporary = temporary_name(path)
    try:
        yield temporary
        os.replace(temporary, path)
    except OSError as exc:
        raise naming(exc, path) from None
    finally:
        with suppress(OSError):
            temporary.unlink(missing_ok=True)


def write_text(path: Path | str, text: str) -> None:
    """``text`` into ``path``, whole or not at all."""
    with replaced(path) as temporary:
        temporary.write_text(text)


def write_bytes(path: Path | str, data: bytes) -> None:
    """``data`` into ``path``, whole or not at all."""
    with replaced(path) as temporary:
        temporary.write_bytes(data)


def remove_all(paths: list[Path]) -> None:
    """Remove what a command wrote before it failed (missing ones are fine)."""
    for path in paths:
        with suppress(OSError):
            path.unlink(missing_ok=True)


def reserve(path: Path, size: int) -> bool:
    """Take ``size`` bytes of the disk now, in the file ``path`` (released by
    :func:`release`), so that a small file can still be written once the disk filled up;
    False if they cannot be taken (nothing is left then)."""
    try:
        with open(path, "wb") as file:
            os.posix_fallocate(file.fileno(), 0, size)
    except OSError:
        with suppress(OSError):
            path.unlink(missing_ok=True)
        return False
    return True


def release(path: Path) -> None:
    """Give back what :func:`reserve` took."""
    with suppress(OSError):
        path.unlink(missing_ok=True)


def cannot_write(
    exc: OSError, what: Path | str | None = None, then: str = "", *, kind: str = ""
) -> str:
    """One line: which file could not be written (``exc``'s, else ``what``; ``kind``, e.g.
    "the bag ", before its name) and why, and what to do. ``then`` is the recovery, said
    after "free space, then" for a full disk (else after the cause)."""
    name = exc.filename if exc.filename is not None else (what or "a file")
    why = exc.strerror or str(exc)
    if exc.errno in FULL:
        fix = f"free space, then {then}" if then else "free space and run it again"
    elif exc.errno == errno.EROFS:
        fix = f"give a writable place, then {then}" if then else "give a writable place"
    elif exc.errno in (errno.EACCES, errno.EPERM):
        fix = f"give a place you may write, then {then}" if then else "give a place you may write"
    else:
        fix = then
    return f"error: cannot write {kind}{name}: {why}" + (f"; {fix}" if fix else "")
