"""A graph tool's standard output holds its answer only (ROS-free).

Fast DDS writes its log (an error such as a shared-memory port it could not open on a busy
machine, with colour codes) on the process's standard output, so ``binform param dump NODE >
params.yaml`` could write a file that is not YAML. :func:`native_output_to_stderr` sends what
native code writes there to standard error instead, and keeps Python's ``sys.stdout`` on the
real standard output.
"""

from __future__ import annotations

import io
import os
import sys

_moved = False


def native_output_to_stderr() -> None:
    """From now on file descriptor 1 is standard error, and ``sys.stdout`` writes to the real
    standard output through a descriptor of its own, buffered as before. Once per process; a
    ``sys.stdout`` that is not a text file on descriptor 1 (a notebook, a test's capture) is
    left alone."""
    global _moved
    old = sys.stdout
    if _moved or not isinstance(old, io.TextIOWrapper):
        return
    try:
        if old.fileno() != 1:
            return
    except io.UnsupportedOperation:
        return
    old.flush()
    answer = os.dup(1)
    os.dup2(sys.stderr.fileno(), 1)
    raw = io.FileIO(answer, "w")
    binary = raw if isinstance(old.buffer, io.RawIOBase) else io.BufferedWriter(raw)
    sys.stdout = io.TextIOWrapper(
        binary,
        encoding=old.encoding,
        errors=old.errors,
        line_buffering=old.line_buffering,
        write_through=old.write_through,
    )
    _moved = True
