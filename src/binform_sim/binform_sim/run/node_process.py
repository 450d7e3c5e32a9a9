"""One process of a run as the launcher sees it (:class:`NodeProcess`: its last lines, its
reports, how it ended), and what each runs in the child before exec: death with the
launcher, a scheduling policy and niceness by its role, and for binform's own processes the
stop signals blocked until their host takes them."""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from binform_common.exit_codes import EXIT_FAILED, EXIT_INTERRUPTED
from binform_common.reports import parse_report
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
    decided: int | None = None  # the exit code it reported before its teardown ("closing")
    closed: bool = False  # its teardown returned (the "resources" report after it came)
    follower: threading.Thread | None = None  # reads its output to the end
    stopped: bool = False  # the launcher's stop signalled it while it ran

    def exit_code(self) -> int | None:
        """Its exit code (None while it runs): the one it decided if only its teardown
        hung (teardown_hung), its own otherwise."""
        if self.process is None or (code := self.process.poll()) is None:
            return None
        if code == EXIT_FAILED and self.follower is not None:
            self.follower.join(timeout=2.0)  # its last reports may still be in the pipe
        return self.decided if self.teardown_hung() else code

    def teardown_hung(self) -> bool:
        """It decided its exit code, and then rclpy's teardown did not return in time: the
        host's watchdog (faulthandler, binform_common.ros.host) ended it with exit 1, its
        work complete."""
        return teardown_hung(
            self.process.returncode if self.process else None, self.decided, self.closed
        )

    def ended_by_stop(self) -> bool:
        """Not started, or ended by the launcher's stop (it was signalled while it ran) as a
        stop ends a process: not a failure when the user stopped the run."""
        return self.process is None or (self.stopped and stopped_cleanly(self.exit_code()))

    def take(self, line: str) -> dict[str, Any] | None:
        """One line of its output: the report it carries (binform_common.reports), or a
        line for its reader, kept among the last 30 (and the first 5 "error: " lines), so
        that a failure is not pushed out of what is shown by the reports after it."""
        if (report := parse_report(line)) is not None:
            return report
        line = line.rstrip()
        self.lines = (self.lines + [line])[-30:]
        if line.startswith("error: ") and len(self.errors) < 5:
            self.errors.append(line)
        return None

    def tail(self) -> list[str]:
        """What it said last: its error lines (a container's may be followed by many lines
        of the nodes it hosts), then its last 8 lines besides."""
        return self.errors + [line for line in self.lines[-8:] if line not in self.errors]

    @property
    def label(self) -> str:
        """How messages name it: the node, or the container and what it hosts."""
        return self.name if self.nodes == [self.name] else f"{self.name} ({', '.join(self.nodes)})"


def teardown_hung(code: int | None, decided: int | None, closed: bool) -> bool:
    """Whether a process that exited with ``code``, having reported ``decided`` before its
    teardown and ``closed`` after it, was ended by the teardown's watchdog (exit 1) after
    deciding another code."""
    return code == EXIT_FAILED and decided is not None and decided != EXIT_FAILED and not closed


def _die_with_parent() -> None:
    """In the child before exec: get SIGTERM when the launcher dies, however it dies."""
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _batch() -> None:
    """Lockstep: a batch job (SCHED_BATCH). Its results do not depend on its timing, and it
    wakes for the messages of every step: as a normal process each wake-up preempts what
    runs (the next node of the chain, or other work on the machine), which made a per-node
    run slower alone and take most of a busy machine (docs/concepts/lockstep.md,
    "Processes")."""
    _die_with_parent()
    with contextlib.suppress(OSError):  # where a sandbox forbids it: the normal policy
        os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))


def _prompt() -> None:
    """Realtime mode: the loop's processes (plant sim, sensor, agents) ask for a higher
    priority, as a robot's control processes do, so that a busy machine delays their ticks
    less; without the permission (not root) they run at the normal priority."""
    _die_with_parent()
    with contextlib.suppress(OSError):
        os.nice(REALTIME_NICENESS)


def _background(lockstep: bool) -> Callable[[], None]:
    """The recorder is outside the lockstep chain: it takes the CPU the loop leaves idle
    (flow control bounds its lag), instead of delaying every step."""

    def background() -> None:
        if lockstep:
            _batch()
        else:
            _die_with_parent()
        os.nice(RECORDER_NICENESS)

    return background


def _role(nodes: list[str], mode: str) -> Callable[[], None]:
    lockstep = mode != "realtime"
    if nodes == [RECORDER]:
        return _background(lockstep)
    if lockstep:
        return _batch
    return _prompt if RECORDER not in nodes else _die_with_parent


def before_exec(nodes: list[str], mode: str, guarded: bool = False) -> Callable[[], None]:
    """What the process hosting ``nodes`` runs before exec: death with the launcher, the
    recorder alone in the background, a lockstep run's processes batch jobs, a realtime
    loop's processes prompt; ``guarded`` (a binform process of the loop, started without
    a --prefix program): SIGINT and SIGTERM blocked until its host can take them."""
    role = _role(nodes, mode)
    if not guarded:
        return role

    def guard() -> None:
        role()
        block_stop_signals()

    return guard


STOP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM})


def block_stop_signals() -> None:
    """In the child before exec: SIGINT and SIGTERM blocked. The mask outlives exec, so a
    stop that comes while the interpreter starts and imports rclpy (seconds on a busy
    machine) waits, pending, instead of ending the process with a KeyboardInterrupt
    traceback or "killed by SIGTERM"; the process's host unblocks them once its handlers
    are in place (binform_common.ros.host.Host) and then stops cleanly. Not for a
    --prefix program (ssh, a debugger), which would pass the mask on to what it starts."""
    signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)


def stopped_cleanly(code: int | None) -> bool:
    """An exit code that a stop signal gives a process: its host's "interrupted" (130), or
    the signal itself (a process that could not take it, e.g. an added node)."""
    return code in (EXIT_INTERRUPTED, -signal.SIGINT, -signal.SIGTERM)
