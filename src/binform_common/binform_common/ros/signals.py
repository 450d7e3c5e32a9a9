"""A binform process's signals: SIGINT and SIGTERM ask it to stop, SIGCONT says it had been
stopped (SIGSTOP). rclpy's own handler would shut the context down at once and lose the
messages in flight; here a stop only sets ``stopping``, which the host's loop looks at
(binform_common.ros.host)."""

from __future__ import annotations

import signal
from types import FrameType


class StopSignals:
    """SIGINT/SIGTERM set ``stopping`` (a second one raises KeyboardInterrupt: stop waiting
    for anything, unless ``closing``: the close's waits are bounded, the teardown has its
    own watchdog); SIGCONT sets ``continued`` (cleared by whoever reads it)."""

    def __init__(self) -> None:
        self.stopping = False
        self.continued = False
        self.closing = False
        signal.signal(signal.SIGINT, self._on_stop)
        signal.signal(signal.SIGTERM, self._on_stop)
        signal.signal(signal.SIGCONT, self._on_continue)

    def _on_stop(self, signum: int, frame: FrameType | None) -> None:
        if self.stopping and not self.closing:
            raise KeyboardInterrupt
        self.stopping = True

    def _on_continue(self, signum: int, frame: FrameType | None) -> None:
        self.continued = True


def ignore_stop_signals() -> None:
    """Once the exit code is decided: a stop signal (the launcher stops every node after a
    failure) would only replace it with "killed by SIGINT" as Python finalizes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
