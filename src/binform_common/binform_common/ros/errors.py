"""What ends a binform process: the run's errors and the exit codes the launcher reads."""

from __future__ import annotations

EXIT_OK, EXIT_FAILED, EXIT_TIMEOUT = 0, 1, 3


class RunError(RuntimeError):
    """A failure that ends the run; the message names the node or topic at fault."""


class PeerTimeout(RunError):
    """A peer stopped answering (or never appeared) within the configured timeout."""
