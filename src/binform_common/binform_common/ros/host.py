"""One binform process: its rclpy context and executor, the nodes it hosts, its exit.

A :class:`Host` holds one node (a node started as its own executable) or several (a
component container, as in ROS 2 composition: each node keeps its own name, parameters file
and topics). Every endpoint is made through :class:`binform_common.ros.transport.Endpoints`;
in a container, messages between its nodes go through its in-process bus, not DDS. The
host's loop (:meth:`Host.spin_until`) is where timeouts, stalls, stop signals and foreign
publishers are looked at; what a node does per step is its driver's
(binform_common.ros.lockstep, binform_common.ros.realtime).
"""

from __future__ import annotations

import faulthandler
import resource
import signal
import sys
import time
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from types import FrameType
from typing import Any

import rclpy
import rclpy.logging
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from binform_common.exit_codes import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_PEER_TIMEOUT
from binform_common.fastdds import participant_ignoring_local_endpoints
from binform_common.local_bus import LocalBus
from binform_common.reports import report
from binform_common.ros.errors import PeerTimeout, RunError
from binform_common.ros.foreign import OtherTypes
from binform_common.ros.hosted import HostedNode
from binform_common.ros.transport import Endpoints
from binform_common.stall_log import STALL_NOT_RUNNING, STALL_RESUMED, STALL_STARTED

RESCUE_AFTER_S = 1.0
FOREIGN_CHECK_S = 0.5  # how often a stepping host looks for foreign publishers
WATCH_S = 0.02  # how often the one-writer subscriptions look for a second publisher
ACK_AFTER_STOP_S = 2.0
TEARDOWN_S = 10.0
# After a stop signal (Ctrl-C) someone waits for the stop, and everything a node keeps is
# closed before its teardown (the recorder's bag in node.end): a teardown that hangs ends
# sooner (measured: a per-node paper run A stopped in 1.2-1.7 s, or 10.3 s with one hang).
TEARDOWN_AFTER_STOP_S = 3.0
# rmw_fastrtps publishes the participant's whole list of endpoints whenever one is created or
# destroyed, so tearing down E endpoints costs O(E^2): measured 1.4 s for 800 and 6.8 s for
# 1,600 (one container at N = 200 holds about 4,800). The watchdog allows for that, twice.
TEARDOWN_S_PER_KILO_ENDPOINTS_SQUARED = 5.0
IN_PROCESS_LINE = "delivered in-process (not over DDS): "


class Host:
    """One process's rclpy context and EventsExecutor, spinning the nodes it holds.

    rclpy's own signal handler shuts the context down at once, which would lose the
    messages in flight; instead SIGINT/SIGTERM set ``stopping`` and the spin loops end
    within ``POLL`` seconds. With ``in_process`` its nodes exchange messages through a
    :class:`LocalBus` (binform_common.local_bus), drained by :meth:`spin_until`; the
    process's participant must then ignore its own endpoints (:func:`run_host` sees to it).
    """

    POLL = 0.05

    def __init__(self, name: str, argv: list[str] | None = None, in_process: bool = False) -> None:
        self.name = name
        self.stopping = False
        self.context = Context()
        self.bus = LocalBus() if in_process else None
        self.endpoints = Endpoints(self.bus)
        rclpy.init(args=argv, context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        signal.signal(signal.SIGINT, self._on_signal)
        signal.signal(signal.SIGTERM, self._on_signal)
        self.continued = False  # a SIGCONT came: the process had been stopped (SIGSTOP)
        signal.signal(signal.SIGCONT, self._on_continue)
        self.executor = EventsExecutor(context=self.context)
        self.nodes: list[HostedNode] = []
        self.served: list[Node] = []  # serve()
        self.planned_nodes = 1  # how many nodes this process will host (a container: its --node)
        self.rescued = 0
        self.log = rclpy.logging.get_logger(name)
        self._until: Future | None = None
        self._wake_at = 0.0
        self._done: Callable[[], bool] = lambda: False
        self._check_foreign = False
        self._foreign_checked = 0.0
        self._other_types = OtherTypes()  # publishers of another type on the graph
        self._looked = 0.0
        self.failure: RunError | None = None  # what a callback failed with (callback())
        self._closing = False  # in close(): a signal only shortens its bounded waits
        # the launcher starts its processes with both blocked (binform_sim.run.node_process):
        # one that came while this process started is taken now, by the handler
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})

    def callback(self, callback: Callable[..., None]) -> Callable[..., None]:
        """``callback`` as an executor callback: then :meth:`notify`. A RunError it raises is
        kept and raised by the host's loop (rclpy's executor would log it first, with a
        stack of rclpy's frames, and the run's error would end in them)."""
        notify = self.notify

        def handle(*args: Any) -> None:
            try:
                callback(*args)
            except RunError as exc:
                if self.failure is None:
                    self.failure = exc
            notify()

        return handle

    def raise_failure(self) -> None:
        """Raise what a callback failed with (once)."""
        failure, self.failure = self.failure, None
        if failure is not None:
            raise failure

    def add(self, node: HostedNode) -> None:
        self.nodes.append(node)
        self.executor.add_node(node.node)

    def serve(self, node: Node) -> None:
        """Spin a node that only serves (a container's parameters node), outside the run's
        loop: no barrier, no steps; destroyed with the others."""
        self.served.append(node)
        self.executor.add_node(node)

    def notify(self) -> None:
        """After a callback: end the current wait of :meth:`spin_until` if its condition now
        holds, a stop signal arrived, its POLL is up, or the bus has deliveries due. Nodes of
        one container keep each other's executor busy, and its timeout is not honoured while
        callbacks keep coming: without this, the loop would never look at ``stopping``,
        timeouts, stalls or foreign publishers."""
        until = self._until
        if (
            until is not None
            and not until.done()
            and (
                self.stopping
                or self.failure is not None
                or self._done()
                or time.monotonic() >= self._wake_at
                or (self.bus is not None and self.bus.queue)
            )
        ):
            until.set_result(True)

    # -- spinning -----------------------------------------------------------------------
    def spin_until(
        self,
        done: Callable[[], bool],
        timeout: float | None,
        waiting_for: Callable[[], str],
        progress: Callable[[], object] = lambda: None,
        stalls_count: Callable[[], bool] = lambda: False,
        awaits: Callable[[], list[str]] = list,
    ) -> None:
        """Spin until ``done()``. ``progress()`` changes whenever work gets done; after
        ``timeout`` s without a change, PeerTimeout naming ``waiting_for()``. Returns early
        (done() false) when stopping. A wait longer than RESCUE_AFTER_S is logged (what it
        waited for, how long it lasted) if ``stalls_count()`` says it is one (not start-up),
        and reported to the launcher with the topics it ``awaits()``."""
        last, last_change = progress(), time.monotonic()
        rescued_at = iterated = last_change
        cpu_iterated, queued_iterated = time.process_time(), runnable_wait_s()
        stalled = False
        self._done = done
        while not done():
            self.raise_failure()
            if self.stopping:
                return
            now, cpu, queued = time.monotonic(), time.process_time(), runnable_wait_s()
            # Paused (SIGSTOP, then SIGCONT) or starved of CPU (runnable, not run): a long gap
            # in which this process hardly ran. Not one: a long gap spent in callbacks (a
            # lagging recorder's backlog), or blocked in a call (Fast DDS pushing to a peer
            # that is itself stopped): that is a wait for the others, a stall.
            gap = now - iterated
            if (
                gap > RESCUE_AFTER_S
                and cpu - cpu_iterated < 0.1 * gap
                and (self.continued or queued - queued_iterated > 0.5 * gap)
            ):
                self.log.warning(f"{STALL_NOT_RUNNING}{gap:.2f} s")
                report("not_running", seconds=gap)
                last_change = rescued_at = now  # not a wait for the others
            self.continued = False
            iterated, cpu_iterated, queued_iterated = now, cpu, queued
            if now - self._looked > WATCH_S:
                self._looked = now
                self.endpoints.look()
            if self._check_foreign and now - self._foreign_checked > FOREIGN_CHECK_S:
                self._foreign_checked = now
                self.check_foreign_publishers()
            current = progress()
            if current != last:
                if stalled:
                    self._log_resumed(now - last_change)
                stalled = False
                last, last_change = current, now
            elif timeout is not None and now - last_change > timeout:
                raise PeerTimeout(f"nothing for {timeout:g} s while waiting for {waiting_for()}")
            elif now - max(last_change, rescued_at) > RESCUE_AFTER_S:
                if not stalled and stalls_count():
                    self.log.warning(
                        f"{STALL_STARTED}{RESCUE_AFTER_S:g} s, waiting for {waiting_for()}"
                    )
                    report("stall", after_s=RESCUE_AFTER_S, topics=awaits())
                    stalled = True
                self.take_pending()
                rescued_at = now
            self._wait(done)
        self.raise_failure()
        if stalled and not self.stopping:
            self._log_resumed(time.monotonic() - last_change)

    def _wait(self, done: Callable[[], bool]) -> None:
        """One slice of at most POLL s: hand over the bus's deliveries, then what DDS has
        (without waiting while the bus has more); or, with nothing on the bus, run the
        executor's callbacks inside its C++ loop until a callback finds done() true (see
        notify()), instead of one Python iteration per message."""
        self._until, self._wake_at = Future(), time.monotonic() + self.POLL
        bus = self.bus
        if bus is not None and bus.queue:
            bus.drain(done, self._wake_at)
            self.executor.spin_until_future_complete(self._until, timeout_sec=0)
        elif not done():
            self.executor.spin_until_future_complete(self._until, timeout_sec=self.POLL)
        self._until = None

    def spin_once(self, timeout: float) -> None:
        """Hand over what the bus holds (for ``timeout`` s at most), then one executor event
        (waiting up to ``timeout`` s for one if the bus was empty)."""
        if self.bus is not None and self.bus.queue:
            self.bus.drain(lambda: False, time.monotonic() + timeout)
            timeout = 0.0
        self.executor.spin_once(timeout_sec=timeout)
        self.raise_failure()

    def _log_resumed(self, seconds: float) -> None:
        self.log.warning(f"{STALL_RESUMED}{seconds:.2f} s")
        report("resumed", seconds=seconds)

    def take_pending(self) -> int:
        """Take and handle what waits in the input queues without an executor event: a
        safety net for an executor event that never comes, used only after the host has
        made no progress for RESCUE_AFTER_S."""
        rescued = sum(node.take_pending() for node in self.nodes)
        if rescued:
            self.rescued += rescued
            self.log.warning(f"took {rescued} message(s) the executor had not announced")
        return rescued

    def check_foreign_publishers(self) -> None:
        """RunError naming every input of a hosted node that has more than its one
        publisher (another run or a tool on this domain), with the publishers' GIDs."""
        foreign = [text for n in self.nodes for text in n.foreign_publishers()]
        foreign += self._other_types([n.node for n in self.nodes])  # DDS matches none
        if foreign:
            raise RunError(
                f"another run or tool publishes on this run's topics (ROS_DOMAIN_ID "
                f"{self.context.get_domain_id()}): {'; '.join(foreign)}; choose another "
                f"--domain-id, or leave it out for a free one"
            )

    def _waiting_for(self, nodes: Sequence[HostedNode]) -> str:
        return "; ".join(f"{n.name}: {n.waiting_for()}" for n in nodes)

    def run(self) -> None:
        """Start-up barrier, each node's start, then spin until every node is done."""
        nodes = self.nodes
        startup = max(n.startup_timeout for n in nodes)
        started = time.monotonic()
        self.spin_until(
            lambda: not any(n.unmatched() for n in nodes),
            startup,
            lambda: (
                "discovery: "
                + "; ".join(
                    f"{n.name}: " + "; ".join(n.unmatched()) for n in nodes if n.unmatched()
                )
            ),
        )
        if self.stopping:
            return
        self.check_foreign_publishers()
        # Discovery of a foreign participant may finish after the barrier: checked again
        # every FOREIGN_CHECK_S while stepping (lockstep only: in realtime mode a restarted
        # node's predecessor may still be listed for a moment).
        self._check_foreign = all(n.mode == "lockstep" for n in nodes)
        self.endpoints.refresh()
        for node in nodes:
            node.announce()
        self.log.info(f"matched after {time.monotonic() - started:.2f} s")
        for node in nodes:
            node.begin()
            if self.stopping:
                return
            node.start()

        def unfinished() -> list[HostedNode]:
            return [n for n in nodes if not n.finished()]

        waiting = list(nodes)

        def all_finished() -> bool:  # checked after every callback: O(1), not O(nodes)
            while waiting and waiting[-1].finished():
                waiting.pop()
            return not waiting

        self.spin_until(
            all_finished,
            min(n.timeout for n in nodes),
            lambda: self._waiting_for(unfinished()),
            progress=lambda: tuple(n.progress() for n in nodes),
            stalls_count=lambda: any(n.stalls_count() for n in unfinished()),
            awaits=lambda: sorted({t for n in unfinished() for t in n.awaits()}),
        )

    def _on_continue(self, signum: int, frame: FrameType | None) -> None:
        self.continued = True

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        if self.stopping and not self._closing:  # a second Ctrl-C: stop waiting for anything
            raise KeyboardInterrupt
        self.stopping = True  # notify() ends the executor's wait at the next callback

    # -- exit ---------------------------------------------------------------------------
    def close(self) -> None:
        """Let every subscriber (the recorder may lag by up to the plant's lead) acknowledge
        what the nodes sent, let each node finish (the recorder closes its bag), then tear
        down. The wait is bounded by ``timeout_s`` after a normal end and by
        ACK_AFTER_STOP_S after a stop signal, and checked in short slices so that a signal
        shortens it (a second one no longer raises: the teardown has its own watchdog)."""
        for node in self.nodes:
            try:
                node.end()
            except RunError as exc:  # another hosted node's callback failing during a drain
                self.log.error(f"while {node.name} finished: {exc}")
        for node in self.nodes:
            if node.realtime is not None:
                node.realtime.print_stats()
        if self.bus is not None:
            self.log.info(f"{IN_PROCESS_LINE}{self.bus.delivered} messages")
        self._closing = True
        budget = (
            ACK_AFTER_STOP_S
            if self.stopping or any(n.mode == "realtime" for n in self.nodes)
            else min((n.timeout for n in self.nodes), default=ACK_AFTER_STOP_S)
        )
        deadline = time.monotonic() + budget
        slice_ = Duration(nanoseconds=int(0.1 * 1e9))
        pending = [pub.dds for node in self.nodes for pub, _ in node.expected]
        while pending and time.monotonic() < deadline:
            pending = [pub for pub in pending if not pub.wait_for_all_acked(slice_)]
            if self.stopping and budget > ACK_AFTER_STOP_S:  # a signal arrived meanwhile
                deadline = min(deadline, time.monotonic() + ACK_AFTER_STOP_S)
        if pending:
            self.log.warning(
                "unacknowledged messages on " + ", ".join(p.topic_name for p in pending)
            )
        # rclpy's teardown has been seen to spin forever in destroy_when_not_in_use (holding
        # the GIL); faulthandler's C watchdog ends the process then.
        endpoints = sum(len([*n.node.publishers, *n.node.subscriptions]) for n in self.nodes)
        base = TEARDOWN_AFTER_STOP_S if self.stopping else TEARDOWN_S
        watchdog = base + TEARDOWN_S_PER_KILO_ENDPOINTS_SQUARED * (endpoints / 1000) ** 2
        faulthandler.dump_traceback_later(watchdog, exit=True)
        started = time.monotonic()
        self.executor.shutdown()
        for node in self.nodes:
            node.node.destroy_node()
        for served in self.served:
            served.destroy_node()
        self.context.try_shutdown()
        faulthandler.cancel_dump_traceback_later()
        if endpoints > 1000:
            self.log.info(f"tore down {endpoints} endpoints in {time.monotonic() - started:.1f} s")


def runnable_wait_s() -> float:
    """Seconds this thread has waited to run while runnable (Linux schedstat; 0 where
    there is none): what a starved process accumulates, a sleeping or stopped one not."""
    try:
        with open("/proc/thread-self/schedstat") as stat:
            return int(stat.read().split()[1]) / 1e9
    except (OSError, IndexError, ValueError):
        return 0.0


NodeFactory = Callable[[Host], Sequence[HostedNode]]


def run_host(
    name: str, build: NodeFactory, argv: list[str] | None = None, in_process: bool = False
) -> int:
    """main() of every binform process: host the nodes ``build`` makes, run them, always
    close; its exit code for the launcher (binform_common.exit_codes)."""
    host = None
    code = EXIT_OK
    try:
        # The participant is made with the first node, and reads its profiles then.
        with participant_ignoring_local_endpoints() if in_process else nullcontext():
            host = Host(name, argv, in_process)
            for node in build(host):
                host.add(node)
        host.run()
        if host.stopping:
            host.log.info("stopped by signal")
    except RunError as exc:
        print(f"error: {exc}", file=sys.stderr, flush=True)
        code = EXIT_PEER_TIMEOUT if isinstance(exc, PeerTimeout) else EXIT_FAILED
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
    finally:
        if host is not None:
            report("closing", code=code)  # decided: a teardown that hangs now keeps it
            host.close()
        maxrss_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        report("resources", cpu_s=time.process_time(), maxrss_kb=maxrss_kb)
        # The exit code is decided: a stop signal now (the launcher stops every node after a
        # failure) would only replace it with "killed by SIGINT" as Python finalizes.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    return code


def run_node(kind: Callable[[Host], HostedNode], argv: list[str] | None = None) -> int:
    """main() of a node started as its own executable (``--ros-args`` from ``argv``)."""
    return run_host("binform", lambda host: [kind(host)], sys.argv[1:] if argv is None else argv)
