"""One process of a run as the launcher sees it (:class:`NodeProcess`), and what each runs
in the child before exec: death with the launcher, and a niceness by its role."""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from binform_sim.run.plan import RECORDER

RECORDER_NICENESS = 10
REALTIME_NICENESS = -5  # realtime loop processes: scheduled promptly on a busy machine
PR_SET_PDEATHSIG = 1


@dataclass
class NodeProcess:
    """One process of a run: a node on its own, or a container hosting several."""

    name: str
    nodes: list[str]
    command: list[str]
    log: Path
    process: subprocess.Popen[str] | None = None
    lines: list[str] = field(default_factory=list)  # the last 30
    errors: list[str] = field(default_factory=list)  # its "error: ..." lines, the first 5

    @property
    def label(self) -> str:
        """How messages name it: the node, or the container and what it hosts."""
        return self.name if self.nodes == [self.name] else f"{self.name} ({', '.join(self.nodes)})"


def _die_with_parent() -> None:
    """In the child before exec: get SIGTERM when the launcher dies, however it dies."""
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _prompt() -> None:
    """Realtime mode: the loop's processes (plant sim, sensor, agents) ask for a higher
    priority, as a robot's control processes do, so that a busy machine delays their ticks
    less; without the permission (not root) they run at the normal priority."""
    _die_with_parent()
    with contextlib.suppress(OSError):
        os.nice(REALTIME_NICENESS)


def _background() -> None:
    """The recorder is outside the lockstep chain: it takes the CPU the loop leaves idle
    (flow control bounds its lag), instead of delaying every step."""
    _die_with_parent()
    os.nice(RECORDER_NICENESS)


def before_exec(nodes: list[str], mode: str) -> Callable[[], None]:
    """What the process hosting ``nodes`` runs before exec: death with the launcher, the
    recorder alone in the background, a realtime loop's processes prompt."""
    if nodes == [RECORDER]:
        return _background
    if mode == "realtime" and RECORDER not in nodes:
        return _prompt
    return _die_with_parent
