"""The exit codes of every binform process and command (ROS-free), in one place."""

from __future__ import annotations

import signal

EXIT_OK = 0
EXIT_FAILED = 1  # the run or command failed; its error line says why
EXIT_INVALID = 2  # bad input or usage, refused before anything was started or written
EXIT_PEER_TIMEOUT = 3  # a node whose peer stopped answering within --timeout
EXIT_INTERRUPTED = 130  # stopped by Ctrl-C or SIGTERM


def exit_text(code: int | None) -> str:
    """How a process ended: 'exit 3', or 'killed by SIGKILL' for a signal."""
    if code is not None and code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit {code}"
