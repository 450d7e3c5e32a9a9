"""What ends a binform process: the run's errors (their exit codes: binform_common.exit_codes)."""

from __future__ import annotations


class RunError(RuntimeError):
    """A failure that ends the run; the message names the node or topic at fault."""


class PeerTimeout(RunError):
    """A peer stopped answering (or never appeared) within the configured timeout."""
