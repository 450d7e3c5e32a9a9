"""What a host's loop watches (binform_common.ros.host): its own progress (a timeout, a
stall logged and reported with the topics waited for), whether the process ran at all
(paused with SIGSTOP, or starved of CPU, from the kernel's schedstat in /proc), and the
budget of the teardown watchdog."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from binform_common.reports import report
from binform_common.ros.errors import PeerTimeout
from binform_common.ros.process import TEARDOWN_S
from binform_common.stall_log import STALL_NOT_RUNNING, STALL_RESUMED, STALL_STARTED

RESCUE_AFTER_S = 1.0
# After a stop signal (Ctrl-C) someone waits for the stop, and everything a node keeps is
# closed before its teardown (the recorder's bag in node.end): a teardown that hangs ends
# sooner (measured: a per-node paper run A stopped in 1.2-1.7 s, or 10.3 s with one hang).
TEARDOWN_AFTER_STOP_S = 3.0
# rmw_fastrtps publishes the participant's whole list of endpoints whenever one is created or
# destroyed, so tearing down E endpoints costs O(E^2): measured 1.4 s for 800 and 6.8 s for
# 1,600 (one container at N = 200 holds about 4,800). The watchdog allows for that, twice.
TEARDOWN_S_PER_KILO_ENDPOINTS_SQUARED = 5.0


def runnable_wait_s() -> float:
    """Seconds this thread has waited to run while runnable (Linux schedstat; 0 where
    there is none): what a starved process accumulates, a sleeping or stopped one not."""
    try:
        with open("/proc/thread-self/schedstat") as stat:
            return int(stat.read().split()[1]) / 1e9
    except (OSError, IndexError, ValueError):
        return 0.0


class Running:
    """Whether the process ran between two looks of the loop. Paused (SIGSTOP, then
    SIGCONT: ``continued()``) or starved of CPU (runnable, not run): a long gap in which it
    hardly ran. Not one: a long gap spent in callbacks (a lagging recorder's backlog), or
    blocked in a call (Fast DDS pushing to a peer that is itself stopped): that is a wait
    for the others, a stall."""

    def __init__(self, continued: Callable[[], bool]) -> None:
        self._continued = continued
        self._at, self._cpu, self._queued = time.monotonic(), time.process_time(), runnable_wait_s()

    def look(self, now: float, log: Any) -> bool:
        """Whether the process did not run since the last look (then logged and reported)."""
        cpu, queued = time.process_time(), runnable_wait_s()
        gap = now - self._at
        stopped = (
            gap > RESCUE_AFTER_S
            and cpu - self._cpu < 0.1 * gap
            and (self._continued() or queued - self._queued > 0.5 * gap)
        )
        if stopped:
            log.warning(f"{STALL_NOT_RUNNING}{gap:.2f} s")
            report("not_running", seconds=gap)
        self._at, self._cpu, self._queued = now, cpu, queued
        return stopped


class Progress:
    """``progress()`` changes whenever work gets done; after ``timeout`` s without a change,
    PeerTimeout naming ``waiting_for()``. A wait longer than RESCUE_AFTER_S is logged (what it
    waited for, how long it lasted) if ``stalls_count()`` says it is one (not start-up), and
    reported to the launcher with the topics it ``awaits()``."""

    def __init__(
        self,
        progress: Callable[[], object],
        timeout: float | None,
        waiting_for: Callable[[], str],
        stalls_count: Callable[[], bool],
        awaits: Callable[[], list[str]],
        log: Any,
    ) -> None:
        self._progress, self._timeout, self._waiting_for = progress, timeout, waiting_for
        self._stalls_count, self._awaits, self._log = stalls_count, awaits, log
        self._last, self._changed = progress(), time.monotonic()
        self._rescued = self._changed
        self.stalled = False

    def not_running(self, now: float) -> None:
        """The process did not run: not a wait for the others."""
        self._changed = self._rescued = now

    def look(self, now: float) -> bool:
        """Whether a rescue is due (nothing for RESCUE_AFTER_S: take what the executor has
        not announced); PeerTimeout once nothing changed for ``timeout`` s."""
        current = self._progress()
        if current != self._last:
            if self.stalled:
                self.resumed()
            self._last, self._changed = current, now
            return False
        if self._timeout is not None and now - self._changed > self._timeout:
            raise PeerTimeout(
                f"nothing for {self._timeout:g} s while waiting for {self._waiting_for()}"
            )
        if now - max(self._changed, self._rescued) <= RESCUE_AFTER_S:
            return False
        if not self.stalled and self._stalls_count():
            self._log.warning(
                f"{STALL_STARTED}{RESCUE_AFTER_S:g} s, waiting for {self._waiting_for()}"
            )
            report("stall", after_s=RESCUE_AFTER_S, topics=self._awaits())
            self.stalled = True
        self._rescued = now
        return True

    def resumed(self) -> None:
        """A stall ended: how long it lasted, logged and reported."""
        seconds = time.monotonic() - self._changed
        self._log.warning(f"{STALL_RESUMED}{seconds:.2f} s")
        report("resumed", seconds=seconds)
        self.stalled = False


def teardown_budget_s(endpoints: int, stopped: bool) -> float:
    """The teardown watchdog's budget for a process of ``endpoints`` endpoints."""
    base = TEARDOWN_AFTER_STOP_S if stopped else TEARDOWN_S
    return base + TEARDOWN_S_PER_KILO_ENDPOINTS_SQUARED * (endpoints / 1000) ** 2
