"""One binform process: its rclpy context and executor, the nodes it hosts, its exit.

A :class:`Host` holds one node (a node started as its own executable) or several (a
component container, as in ROS 2 composition: each node keeps its own name, parameters file
and topics). Every endpoint is made through :class:`binform_common.ros.transport.Endpoints`;
in a container, messages between its nodes go through its in-process bus, not DDS. The
host's loop (:meth:`Host.spin_until`) is where timeouts, stalls (binform_common.ros.watch),
stop signals (binform_common.ros.signals) and foreign publishers are looked at; the
start-up barrier is binform_common.ros.barrier; what a node does per step is its driver's
(binform_common.ros.lockstep, binform_common.ros.realtime).
"""

from __future__ import annotations

import resource
import signal
import sys
import time
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from typing import Any

import rclpy.logging
from rclpy.duration import Duration
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.task import Future

from binform_common.exit_codes import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_PEER_TIMEOUT
from binform_common.fastdds import participant_ignoring_local_endpoints
from binform_common.local_bus import LocalBus
from binform_common.reports import report
from binform_common.ros.barrier import start_up
from binform_common.ros.errors import PeerTimeout, RunError
from binform_common.ros.foreign import OtherTypes
from binform_common.ros.hosted import HostedNode
from binform_common.ros.process import ros_context, tear_down
from binform_common.ros.signals import StopSignals, ignore_stop_signals
from binform_common.ros.transport import Endpoints
from binform_common.ros.watch import Progress, Running, teardown_budget_s

FOREIGN_CHECK_S = 0.5  # how often a stepping host looks for foreign publishers
WATCH_S = 0.02  # how often the one-writer subscriptions look for a second publisher
ACK_AFTER_STOP_S = 2.0
IN_PROCESS_LINE = "delivered in-process (not over DDS): "


class Host:
    """One process's rclpy context and EventsExecutor, spinning the nodes it holds.

    A stop signal (binform_common.ros.signals) only sets ``stopping``: the spin loops end
    within ``POLL`` seconds, and nothing in flight is lost. With ``in_process`` its nodes
    exchange messages through a :class:`LocalBus` (binform_common.local_bus), drained by
    :meth:`spin_until`; the process's participant must then ignore its own endpoints
    (:func:`run_host` sees to it).
    """

    POLL = 0.05

    def __init__(self, name: str, argv: list[str] | None = None, in_process: bool = False) -> None:
        self.name = name
        self.context = ros_context(argv)
        self.signals = StopSignals()
        self.bus = LocalBus() if in_process else None
        self.endpoints = Endpoints(self.bus, self.callback)
        self.executor = EventsExecutor(context=self.context)
        self.nodes: list[HostedNode] = []
        self.served: list[Node] = []  # serve()
        self.planned_nodes = 1  # how many nodes this process will host (a container: its --node)
        self.rescued = 0
        self.log = rclpy.logging.get_logger(name)
        self._until: Future | None = None
        self._wake_at = 0.0
        self._done: Callable[[], bool] = lambda: False
        self.watch_publishers = False  # look for foreign publishers while stepping (barrier)
        self._foreign_checked = 0.0
        self._other_types = OtherTypes()  # publishers of another type on the graph
        self._looked = 0.0
        self.failure: RunError | None = None  # what a callback failed with (callback())
        # the launcher starts its processes with both blocked (binform_sim.run.node_process):
        # one that came while this process started is taken now, by the handler
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})

    @property
    def stopping(self) -> bool:
        """A stop signal came (SIGINT, SIGTERM)."""
        return self.signals.stopping

    @property
    def in_process(self) -> bool:
        """Whether hosted nodes exchange messages through the bus (not DDS)."""
        return self.bus is not None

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
                self.signals.stopping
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
        """Spin until ``done()``; returns early (done() false) when stopping. Timeouts and
        stalls: binform_common.ros.watch.Progress (of ``progress``, ``timeout``,
        ``waiting_for``, ``stalls_count``, ``awaits``); a process that did not run:
        binform_common.ros.watch.Running."""
        watched = Progress(progress, timeout, waiting_for, stalls_count, awaits, self.log)
        running = Running(self._continued)
        self._done = done
        while not done():
            self.raise_failure()
            if self.stopping:
                return
            now = time.monotonic()
            if running.look(now, self.log):
                watched.not_running(now)
            self._look(now)
            if watched.look(now):
                self.take_pending()
            self._wait(done)
        self.raise_failure()
        if watched.stalled and not self.stopping:
            watched.resumed()

    def _continued(self) -> bool:
        """Whether a SIGCONT came since the last look."""
        continued, self.signals.continued = self.signals.continued, False
        return continued

    def _look(self, now: float) -> None:
        """The one-writer subscriptions every WATCH_S, foreign publishers every
        FOREIGN_CHECK_S (while stepping, where the drivers ask for it)."""
        if now - self._looked > WATCH_S:
            self._looked = now
            self.endpoints.look()
        if self.watch_publishers and now - self._foreign_checked > FOREIGN_CHECK_S:
            self._foreign_checked = now
            self.check_foreign_publishers()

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

    def drain_until_quiet(
        self, more: Callable[[], bool], progress: Callable[[], object], idle_s: float, max_s: float
    ) -> None:
        """After the loop (a stop, a failure, or realtime's end): keep taking what arrives,
        while ``more()``, until ``progress()`` has not changed for ``idle_s`` s, for ``max_s``
        s at most (the recorder's drain)."""
        last, changed = progress(), time.monotonic()
        deadline = changed + max_s
        while more() and time.monotonic() - changed < idle_s and time.monotonic() < deadline:
            self.endpoints.look()
            if self.bus is not None and self.bus.queue:
                self.bus.drain(lambda: False, time.monotonic() + self.POLL)
                self.executor.spin_once(timeout_sec=0.0)
            else:
                self.executor.spin_once(timeout_sec=self.POLL)
            self.raise_failure()
            current = progress()
            if current != last:
                last, changed = current, time.monotonic()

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

    def run(self) -> None:
        """Start-up barrier (binform_common.ros.barrier), then spin until every node is
        done."""
        if not start_up(self):
            return
        nodes = self.nodes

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
            lambda: "; ".join(f"{n.name}: {n.waiting_for()}" for n in unfinished()),
            progress=lambda: tuple(n.progress() for n in nodes),
            stalls_count=lambda: any(n.stalls_count() for n in unfinished()),
            awaits=lambda: sorted({t for n in unfinished() for t in n.awaits()}),
        )

    # -- exit ---------------------------------------------------------------------------
    def close(self) -> None:
        """Let every subscriber (the recorder may lag by up to the plant's lead) acknowledge
        what the nodes sent, let each node finish (the recorder closes its bag), then tear
        down. The wait is bounded by ``timeout_s`` after a normal end and by
        ACK_AFTER_STOP_S after a stop signal (or where a driver says so: realtime), and
        checked in short slices so that a signal shortens it (a second one no longer
        raises: the teardown has its own watchdog)."""
        for node in self.nodes:
            try:
                node.end()
            except RunError as exc:  # another hosted node's callback failing during a drain
                self.log.error(f"while {node.name} finished: {exc}")
        for node in self.nodes:
            node.driver.report()
        if self.bus is not None:
            self.log.info(f"{IN_PROCESS_LINE}{self.bus.delivered} messages")
        self.signals.closing = True
        self._await_acknowledgements()
        endpoints = sum(len([*n.node.publishers, *n.node.subscriptions]) for n in self.nodes)
        started = time.monotonic()
        hosted = [*(n.node for n in self.nodes), *self.served]
        tear_down(self.context, hosted, teardown_budget_s(endpoints, self.stopping), self.executor)
        if endpoints > 1000:
            self.log.info(f"tore down {endpoints} endpoints in {time.monotonic() - started:.1f} s")

    def _await_acknowledgements(self) -> None:
        brief = self.stopping or any(n.driver.brief_close for n in self.nodes)
        budget = (
            ACK_AFTER_STOP_S
            if brief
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
        ignore_stop_signals()  # the exit code is decided
    return code


def run_node(kind: Callable[[Host], HostedNode], argv: list[str] | None = None) -> int:
    """main() of a node started as its own executable (``--ros-args`` from ``argv``)."""
    return run_host("binform", lambda host: [kind(host)], sys.argv[1:] if argv is None else argv)
