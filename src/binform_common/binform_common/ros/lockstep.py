"""The lockstep protocol's node side: QoS, start-up barrier, stop signals, clean exit.

Protocol (one step k, t_k = k dt):
1. the plant sim publishes /clock = t_k, every /agent_i/odom and /agent_i/velocity_error
   stamped t_k;
2. the coarse sensor, once it holds all odometry stamped t_k, publishes every /edge_k/sign;
3. agent i, once it holds its edges' signs and its velocity error stamped t_k, publishes
   /agent_i/cmd_vel, /agent_i/force (and /agent_i/controller_state) stamped t_k;
4. the plant sim, once it holds every agent's commands stamped t_k, integrates to t_{k+1}
   and publishes step k+1.

Start-up: every node waits until each of its publishers has its expected subscribers and
each of its subscriptions has a publisher, then announces itself on /binform/ready
(transient local); the plant sim starts step 0 only when every expected node has announced.
A node whose inputs stop arriving for ``timeout_s`` ends the run with an error that names
what it was waiting for. Each node is done by itself after step K.

Template method (after ChoiRbot's layering): a node declares its per-step inputs with
:meth:`LockstepNode.step_input`; the base decodes each message, checks that it is stamped with
the current step t_k, holds its value, and once every input of step k is held calls the
node's :meth:`LockstepNode.on_step` with the values in declaration order, then advances k.
A node writes only what it computes from them. Every node is driven by its callbacks.

Placement: a :class:`Host` is one process's rclpy context and EventsExecutor. It holds one
node (a node started as its own executable) or several (a component container, as in ROS 2
composition: each node keeps its own name, parameters file and topics). Every endpoint is
made through :class:`binform_common.ros.transport.Endpoints`; in a container, messages
between its nodes go through its in-process bus, not DDS.

Everything here is reliable and volatile with KEEP_ALL history: in lockstep at most one
sample per topic is in flight between loop nodes, and the recorder (outside the loop) must
never lose one; the plant sim bounds how far it runs ahead of the recorder.
"""

from __future__ import annotations

import faulthandler
import resource
import signal
import struct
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
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rclpy.time import Time
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from binform_common import topics
from binform_common.fastdds import participant_ignoring_local_endpoints
from binform_common.local_bus import LocalBus
from binform_common.ros.realtime import REALTIME_QOS, RealtimeDriver
from binform_common.ros.transport import Endpoints, Inlet, Outlet
from binform_common.stall_log import STALL_NOT_RUNNING, STALL_RESUMED, STALL_STARTED
from binform_common.stamps import NS_PER_S, stamp_of, step_ns, step_of

STEP_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=64,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# Every node announces itself once, and all of them may do so before the plant sim reads any:
# a keep-last reader history (one instance: String has no key) would drop the oldest.
READY_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_ALL,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

EXIT_OK, EXIT_FAILED, EXIT_TIMEOUT = 0, 1, 3
_CLOCK = struct.Struct("<iI")
RESCUE_AFTER_S = 1.0
FOREIGN_CHECK_S = 0.5  # how often a stepping host looks for foreign publishers
ACK_AFTER_STOP_S = 2.0
TEARDOWN_S = 10.0
# rmw_fastrtps publishes the participant's whole list of endpoints whenever one is created or
# destroyed, so tearing down E endpoints costs O(E^2): measured 1.4 s for 800 and 6.8 s for
# 1,600 (one container at N = 200 holds about 4,800). The watchdog allows for that, twice.
TEARDOWN_S_PER_KILO_ENDPOINTS_SQUARED = 5.0
IN_PROCESS_LINE = "delivered in-process (not over DDS): "


class RunError(RuntimeError):
    """A failure that ends the run; the message names the node or topic at fault."""


class PeerTimeout(RunError):
    """A peer stopped answering (or never appeared) within the configured timeout."""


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
        self.executor = EventsExecutor(context=self.context)
        self.nodes: list[LockstepNode] = []
        self.rescued = 0
        self.log = rclpy.logging.get_logger(name)
        self._until: Future | None = None
        self._wake_at = 0.0
        self._done: Callable[[], bool] = lambda: False
        self._check_foreign = False
        self._foreign_checked = 0.0

    def add(self, node: LockstepNode) -> None:
        self.nodes.append(node)
        self.executor.add_node(node.node)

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
    ) -> None:
        """Spin until ``done()``. ``progress()`` changes whenever work gets done; after
        ``timeout`` s without a change, PeerTimeout naming ``waiting_for()``. Returns early
        (done() false) when stopping. A wait longer than RESCUE_AFTER_S is logged (what it
        waited for, how long it lasted) if ``stalls_count()`` says it is one (not start-up)."""
        last, last_change = progress(), time.monotonic()
        rescued_at = iterated = last_change
        cpu_iterated = time.process_time()
        stalled = False
        self._done = done
        while not done():
            if self.stopping:
                return
            now, cpu = time.monotonic(), time.process_time()
            # Paused (SIGSTOP) or starved of CPU: a long gap in which this process hardly ran
            # (a long gap spent in callbacks, e.g. a lagging recorder's backlog, is not one).
            if now - iterated > RESCUE_AFTER_S and cpu - cpu_iterated < 0.1 * (now - iterated):
                self.log.warning(f"{STALL_NOT_RUNNING}{now - iterated:.2f} s")
                last_change = rescued_at = now  # not a wait for the others
            iterated, cpu_iterated = now, cpu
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
                    stalled = True
                self.take_pending()
                rescued_at = now
            self._wait(done)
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

    def _log_resumed(self, seconds: float) -> None:
        self.log.warning(f"{STALL_RESUMED}{seconds:.2f} s")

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
        if foreign:
            raise RunError(
                f"another run or tool publishes on this run's topics (ROS_DOMAIN_ID "
                f"{self.context.get_domain_id()}): {'; '.join(foreign)}; choose another "
                f"--domain-id, or leave it out for a free one"
            )

    def _waiting_for(self, nodes: Sequence[LockstepNode]) -> str:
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

        def unfinished() -> list[LockstepNode]:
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
        )

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        if self.stopping:  # a second Ctrl-C: stop waiting for anything
            raise KeyboardInterrupt
        self.stopping = True  # notify() ends the executor's wait at the next callback

    # -- exit ---------------------------------------------------------------------------
    def close(self) -> None:
        """Let every subscriber (the recorder may lag by up to the plant's lead) acknowledge
        what the nodes sent, let each node finish (the recorder closes its bag), then tear
        down. The wait is bounded by ``timeout_s`` after a normal end and by
        ACK_AFTER_STOP_S after a stop signal, and checked in short slices so that a signal
        still ends it."""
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
        watchdog = TEARDOWN_S + TEARDOWN_S_PER_KILO_ENDPOINTS_SQUARED * (endpoints / 1000) ** 2
        faulthandler.dump_traceback_later(watchdog, exit=True)
        started = time.monotonic()
        self.executor.shutdown()
        for node in self.nodes:
            node.node.destroy_node()
        self.context.try_shutdown()
        faulthandler.cancel_dump_traceback_later()
        if endpoints > 1000:
            self.log.info(f"tore down {endpoints} endpoints in {time.monotonic() - started:.1f} s")


class LockstepNode:
    """One binform node on a :class:`Host`: its parameters, endpoints and step inputs.

    With the parameter ``mode: realtime`` the same node runs on a timer instead
    (:class:`binform_common.ros.realtime.RealtimeDriver`): its step inputs are held (zero-order
    hold) and :meth:`on_step` is called at the node's own rate with the latest values.

    ``cli_args`` (``--ros-args -r __node:=NAME --params-file FILE``) give a node hosted with
    others its own name and parameters; a node alone in its process takes them from the
    process's command line instead."""

    CLOCK_MASTER = False  # realtime: the node whose timer makes simulation time (the plant)
    TIMED = True  # realtime: runs on a timer (the recorder only takes what arrives)

    def __init__(self, host: Host, name: str, cli_args: list[str] | None = None) -> None:
        self.host = host
        # No rosout and no parameter services: fewer endpoints, faster discovery.
        self.node = Node(
            name,
            context=host.context,
            cli_args=cli_args,
            use_global_arguments=cli_args is None,
            automatically_declare_parameters_from_overrides=True,
            enable_rosout=False,
            start_parameter_services=False,
        )
        self.name = self.node.get_name()
        # Created now so that it is discovered with everything else; published once matched.
        self._ready = self.control_publisher(String, topics.READY, READY_QOS)
        self.expected: list[tuple[Outlet, int]] = []
        self._inputs: list[Inlet] = []
        self.log = self.node.get_logger()
        self.steps = int(self.parameter("steps"))
        self.timeout = float(self.parameter("timeout_s"))
        self.startup_timeout = float(self.parameter("startup_timeout_s", 60.0))
        self.dt_ns = step_ns(float(self.parameter("dt")))
        self._step_topics: list[str] = []
        self._held: list[Any] = []
        self._pending = 0
        self.k = 0
        self.stamp = stamp_of(0, self.dt_ns)
        self.mode = mode = str(self.parameter("mode", "lockstep"))
        if mode not in ("lockstep", "realtime"):
            raise RunError(f"{self.name}: parameter mode is {mode!r}; use lockstep or realtime")
        timed = mode == "realtime" and self.TIMED
        self.realtime = RealtimeDriver(self, self.CLOCK_MASTER) if timed else None

    # -- parameters ---------------------------------------------------------------------
    def parameters(self) -> dict[str, Any]:
        """All parameters as a flat {dotted.name: value} dict."""
        by_name: dict[str, Any] = self.node.get_parameters_by_prefix("")
        return {name: p.value for name, p in by_name.items()}

    def parameter(self, name: str, default: Any = None) -> Any:
        if self.node.has_parameter(name):
            return self.node.get_parameter(name).value
        if default is None:
            raise RunError(
                f"{self.node.get_name()}: parameter {name!r} is missing; start the "
                f"node with the parameters file that `binform run` writes"
            )
        return default

    # -- endpoints ----------------------------------------------------------------------
    def publisher(
        self, msg_type: type, topic: str, subscribers: int, qos: QoSProfile = STEP_QOS
    ) -> Outlet:
        """A publisher that start-up waits on until it has ``subscribers`` subscriptions."""
        if self.mode == "realtime" and qos is STEP_QOS:
            qos = REALTIME_QOS
        pub = self.host.endpoints.publisher(self.node, msg_type, topic, qos)
        self.expected.append((pub, subscribers))
        return pub

    def subscription(
        self,
        msg_type: type,
        topic: str,
        callback: Callable[[bytes], None],
        qos: QoSProfile = STEP_QOS,
    ) -> Inlet:
        """A raw (serialized bytes) subscription that start-up waits on for a publisher, and
        that must have no publisher besides this run's one."""
        if self.mode == "realtime" and qos is STEP_QOS:
            qos = REALTIME_QOS
        sub = self.host.endpoints.subscription(
            self.node,
            msg_type,
            topic,
            callback,
            qos,
            raw=True,
            on_dds=self.notifying,
            foreign=lambda data: self.foreign_message(topic, data),
        )
        self._inputs.append(sub)
        return sub

    def control_publisher(
        self, msg_type: type, topic: str, qos: QoSProfile = LATCHED_QOS
    ) -> Outlet:
        """A publisher of the run's control topics (/binform/ready, /binform/recorded,
        realtime diagnostics): nothing waits on it."""
        return self.host.endpoints.publisher(self.node, msg_type, topic, qos)

    def control_subscription(
        self,
        msg_type: type,
        topic: str,
        callback: Callable[[Any], None],
        qos: QoSProfile = LATCHED_QOS,
    ) -> Inlet:
        """A subscription (message objects) to a control topic, which many nodes may publish."""
        return self.host.endpoints.subscription(
            self.node, msg_type, topic, callback, qos, raw=False, on_dds=self.notifying
        )

    def timer(self, period_s: float, callback: Callable[[], None]) -> None:
        """``callback`` every ``period_s`` (wall clock), then the host's :meth:`Host.notify`."""
        notify = self.host.notify

        def on_timer() -> None:
            callback()
            notify()

        self.node.create_timer(period_s, on_timer)

    def notifying(self, callback: Callable[[Any], None]) -> Callable[[Any], None]:
        """``callback``, then let the host end its current wait if its condition holds."""
        notify = self.host.notify

        def handle(message: Any) -> None:
            callback(message)
            notify()

        return handle

    def step_input(
        self,
        msg_type: type,
        topic: str,
        decode: Callable[[bytes], tuple[int, int, Any]],
        check: Callable[[Any], str | None] = lambda value: None,
        initial: Any = None,
    ) -> None:
        """An input that arrives once per step, stamped t_k: ``decode(data)`` gives
        (sec, nanosec, value), ``check(value)`` why the value is refused (binform_common.
        inputs). Once every step input of step k is held, :meth:`on_step`. A message that
        does not decode, fails its check or is stamped with another step ends the run
        (RunError naming the topic) before anything uses it.

        Realtime mode: the latest sample is held with its stamp (``initial``, if given, from
        t = 0) and :meth:`on_step` runs on the node's timer; a sample older than the one
        held is dropped and counted, nothing waits."""
        if self.realtime is not None:
            self._realtime_input(msg_type, topic, decode, check, initial)
            return
        slot = len(self._step_topics)
        self._step_topics.append(topic)
        self._held.append(None)
        self._pending += 1
        name, host = self.name, self.host

        def receive(data: bytes) -> None:
            if host.stopping:  # no step after a stop (a container's recorder still drains)
                return
            sec, nanosec, value = self.checked(topic, decode, check, data)
            if (sec, nanosec) != self.stamp:
                raise RunError(
                    f"{name}: {topic} stamped step {step_of(sec, nanosec, self.dt_ns)}"
                    f" while at step {self.k}"
                    + (self.publishers_note(topic) or ": the lockstep protocol was broken")
                )
            held = self._held
            if held[slot] is not None:
                raise RunError(
                    f"{name}: {topic} arrived twice in step {self.k}" + self.publishers_note(topic)
                )
            held[slot] = value
            self._pending -= 1
            if not self._pending:
                self._held = [None] * len(held)
                self._pending = len(held)
                self.on_step(held)
                self.k += 1
                self.stamp = stamp_of(self.k, self.dt_ns)
                self.stepped()

        self.subscription(msg_type, topic, receive)

    def checked(
        self,
        topic: str,
        decode: Callable[[bytes], tuple[int, int, Any]],
        check: Callable[[Any], str | None],
        data: bytes,
    ) -> tuple[int, int, Any]:
        """(sec, nanosec, value) of a step input's message, or RunError naming the topic,
        what was wrong and (if any besides this run's) its publishers; used by both drivers."""
        try:
            sec, nanosec, value = decode(data)
        except (ValueError, struct.error) as exc:
            raise RunError(
                f"{self.name}: {topic}: a message of {len(data)} bytes that is not one of this "
                f"run ({exc}){self.publishers_note(topic)}"
            ) from None
        problem = check(value)
        if problem is not None:
            raise RunError(
                f"{self.name}: {topic} carried {problem}; nothing was used"
                + self.publishers_note(topic)
            )
        return sec, nanosec, value

    def _realtime_input(
        self,
        msg_type: type,
        topic: str,
        decode: Callable[[bytes], tuple[int, int, Any]],
        check: Callable[[Any], str | None],
        initial: Any,
    ) -> None:
        assert self.realtime is not None
        self._step_topics.append(topic)
        hold = self.realtime.input(topic, initial)

        def receive(data: bytes) -> None:
            sec, nanosec, value = self.checked(topic, decode, check, data)
            hold(sec * NS_PER_S + nanosec, value)

        self.subscription(msg_type, topic, receive)

    def follow_sim_clock(self) -> None:
        """Subscribe to /clock and drive this node's ROS clock from it (sim time).

        This is what use_sim_time does, with a raw subscription: rclpy's TimeSource builds a
        Clock message and a Time object for every step, which cost a quarter of the step
        rate with six followers. Parameter files therefore set use_sim_time: false."""
        clock: Any = self.node.get_clock()  # rclpy's Clock; its ROS-time setters are untyped
        clock._set_ros_time_is_active(True)
        override = clock.set_ros_time_override
        unpack = _CLOCK.unpack_from
        realtime = self.realtime

        def on_clock(data: bytes) -> None:
            sec, nanosec = unpack(data, 4)
            override(Time(seconds=sec, nanoseconds=nanosec))
            if realtime is not None:
                realtime.on_clock(sec * NS_PER_S + nanosec)

        self.subscription(Clock, topics.CLOCK, on_clock)

    def unmatched(self) -> list[str]:
        """The endpoints that start-up still waits on."""
        missing = [
            f"{p.topic_name} has {p.subscription_count()} of {n} subscribers"
            for p, n in self.expected
            if p.subscription_count() < n
        ]
        return missing + [
            f"{s.topic_name} has no publisher" for s in self._inputs if s.publisher_count() < 1
        ]

    def publishers_note(self, topic: str) -> str:
        """'; 2 publishers on TOPIC: /a (gid ..), /b (gid ..)' if the topic has more than
        the one publisher the run gives it (a foreign participant), else ''."""
        infos = self.node.get_publishers_info_by_topic(topic)
        if len(infos) <= 1:
            return ""
        named = ", ".join(
            (
                "a participant discovery has not named yet"
                if info.node_name == "_NODE_NAME_UNKNOWN_"
                else f"{info.node_namespace.rstrip('/')}/{info.node_name}"
            )
            + f" (gid {'.'.join(f'{b:02x}' for b in info.endpoint_gid)})"
            for info in infos
        )
        return (
            f"; {len(infos)} publishers on {topic}: {named}: another run or tool is on "
            f"ROS_DOMAIN_ID {self.host.context.get_domain_id()}"
        )

    def foreign_publishers(self) -> list[str]:
        """The inputs with more than their one publisher, each with its publishers."""
        return [
            self.publishers_note(s.topic_name).removeprefix("; ")
            for s in self._inputs
            if s.publisher_count() > 1
        ]

    def foreign_message(self, topic: str, data: bytes) -> None:
        """A message DDS brought on ``topic`` while this run's publisher of it is hosted in
        this process: another participant's, whatever it holds. RunError naming the topic
        and its publishers; nothing is used (the recorder leaves it out instead)."""
        raise RunError(
            f"{self.name}: {topic}: a message of {len(data)} bytes from another participant "
            f"(this run's publisher of it is in this process): another run or tool publishes "
            f"on this run's topics{self.publishers_note(topic)}; nothing was used"
        )

    def announce(self) -> None:
        """Start-up barrier: this node's endpoints are matched."""
        self._ready.publish(String(data=self.name))

    def take_pending(self) -> int:
        """Take and handle what waits in the input queues without an executor event."""
        rescued = 0
        for sub in (inlet.dds for inlet in self._inputs):
            while True:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is None:
                    break
                rescued += 1
                sub.callback(taken[0])
        return rescued

    # -- what a node may override ---------------------------------------------------------
    def on_step(self, values: list[Any]) -> None:
        """What the node computes at step k from its step inputs (declaration order)."""
        raise NotImplementedError

    def stepped(self) -> None:
        """After step k - 1 was handled and k advanced (the plant sim publishes step k)."""

    def begin(self) -> None:
        """After the start-up barrier, before the steps (the plant sim publishes step 0)."""

    def start(self) -> None:
        """After :meth:`begin`: realtime mode starts the node's timer."""
        if self.realtime is not None:
            self.realtime.start()

    def finished(self) -> bool:
        """Done with the run: every step handled (realtime: the run's end time reached)."""
        if self.realtime is not None:
            return self.realtime.finished()
        return self.k > self.steps

    def progress(self) -> object:
        """Changes with every input taken (realtime: with simulation time)."""
        if self.realtime is not None:
            return self.realtime.progress()
        return self.k, self._pending

    def stalls_count(self) -> bool:
        """A wait now is a stall (not start-up)."""
        return self.k > 0

    def waiting_for(self) -> str:
        """The step inputs of step k not yet held (for timeouts and stall logs)."""
        if self.realtime is not None:
            return self.realtime.waiting_for()
        missing = [t for t, v in zip(self._step_topics, self._held) if v is None]
        return f"step {self.k}: " + ", ".join(missing)

    def end(self) -> None:
        """After spinning, before the acknowledgement wait and teardown (always called)."""


NodeFactory = Callable[[Host], Sequence[LockstepNode]]


def run_host(
    name: str, build: NodeFactory, argv: list[str] | None = None, in_process: bool = False
) -> int:
    """main() of every binform process: host the nodes ``build`` makes, run them, always
    close; exit codes for the launcher (0, 1 failed, 3 a peer timed out, 130 interrupted)."""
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
        code = EXIT_TIMEOUT if isinstance(exc, PeerTimeout) else EXIT_FAILED
    except KeyboardInterrupt:
        code = 130
    finally:
        if host is not None:
            host.close()
        print(f"cpu_s {time.process_time():.3f}", flush=True)
        print(f"maxrss_kb {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}", flush=True)
    return code


def run_node(kind: Callable[[Host], LockstepNode], argv: list[str] | None = None) -> int:
    """main() of a node started as its own executable (``--ros-args`` from ``argv``)."""
    return run_host("binform", lambda host: [kind(host)], sys.argv[1:] if argv is None else argv)
