"""The node API every binform node is written against, whatever drives it.

Template method (after ChoiRbot's layering): a node declares its per-step inputs with
:meth:`BinformNode.step_input` and computes in :meth:`BinformNode.on_step` from their values,
in declaration order; it writes only what it computes from them. Its driver decides when
on_step runs: the lockstep driver (binform_common.ros.lockstep) once every input of step k is
held, the realtime driver (binform_common.ros.realtime) on the node's timer with the latest
values held. Parameters, endpoints (made through the host's one seam,
binform_common.ros.transport) and the checks of every message are the node's, the same in
both modes.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.time import Time
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from binform_common import topics
from binform_common.inputs import Check, Decode, FromValues
from binform_common.local_bus import Receiver, control, step_input
from binform_common.ros.errors import RunError
from binform_common.ros.foreign import message_text
from binform_common.ros.host import Host
from binform_common.ros.hosted import Driver
from binform_common.ros.lockstep import LockstepDriver
from binform_common.ros.qos import LATCHED_QOS, READY_QOS, STEP_QOS
from binform_common.ros.realtime import RealtimeDriver, RealtimeObserver
from binform_common.ros.transport import Guard, Inlet, Outlet
from binform_common.stamps import NS_PER_S, stamp_of, step_ns

_CLOCK = struct.Struct("<iI")
SERVED_UP_TO = 32  # nodes in one container that still serve their parameters


FIXED_PARAMETERS = (
    "a binform node reads its parameters once, at start-up, from the run's parameters file "
    "(the lockstep loop and the bag depend on them): change the scenario instead "
    "(binform run SCENARIO --set PATH=VALUE)"
)


def refuse_changes(parameters: list[Parameter]) -> SetParametersResult:
    """The nodes' parameters are read-only while they run (say why to ``ros2 param set``)."""
    return SetParametersResult(successful=False, reason=FIXED_PARAMETERS)


class BinformNode:
    """One binform node on a :class:`Host`: its parameters, endpoints and step inputs.

    Its ``driver`` (chosen once, by the parameter ``mode``) is a :class:`LockstepDriver`, or
    with ``mode: realtime`` a :class:`RealtimeDriver`: its step inputs are then held
    (zero-order hold) and :meth:`on_step` is called at the node's own rate with the latest
    values. Two roles are the class's: CLOCK_MASTER (the plant: its timer makes simulation
    time) and TIMED = False (an observer, the recorder: it takes what arrives, on no timer;
    its realtime driver is a :class:`RealtimeObserver`). What differs between the modes
    (QoS, publisher checks, the close) is the driver's, not a branch here.

    ``cli_args`` (``--ros-args -r __node:=NAME --params-file FILE``) give a node hosted with
    others its own name and parameters; a node alone in its process takes them from the
    process's command line instead."""

    CLOCK_MASTER = False  # realtime: the node whose timer makes simulation time (the plant)
    TIMED = True  # realtime: runs on a timer (the recorder only takes what arrives)

    def __init__(self, host: Host, name: str, cli_args: list[str] | None = None) -> None:
        self.host = host
        # No rosout (fewer endpoints, faster discovery). Parameter services, read-only, so
        # that `binform param` (or ros2 param) can ask a node what it was given, unless its
        # container hosts more than SERVED_UP_TO nodes: six services per node cost too much
        # there (N = 200: start-up 3.5 -> 4.8 s and teardown 17 s longer, measured), and the
        # container's own node serves them all (binform_common.ros.container.parameters_node).
        alone = cli_args is None
        self.node = Node(
            name,
            context=host.context,
            cli_args=cli_args,
            use_global_arguments=alone,
            automatically_declare_parameters_from_overrides=True,
            enable_rosout=False,
            start_parameter_services=alone or host.planned_nodes <= SERVED_UP_TO,
        )
        self.node.add_on_set_parameters_callback(refuse_changes)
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
        self.k = 0
        self.stamp = stamp_of(0, self.dt_ns)
        self.mode = mode = str(self.parameter("mode", "lockstep"))
        drivers: dict[str, Callable[[], Driver]] = {
            "lockstep": lambda: LockstepDriver(self),
            "realtime": lambda: (
                RealtimeDriver(self, self.CLOCK_MASTER) if self.TIMED else RealtimeObserver(self)
            ),
        }
        if mode not in drivers:
            raise RunError(f"{self.name}: parameter mode is {mode!r}; use lockstep or realtime")
        self.driver: Driver = drivers[mode]()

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
        if qos is STEP_QOS:
            qos = self.driver.step_qos
        pub = self.host.endpoints.publisher(self.node, msg_type, topic, qos)
        self.expected.append((pub, subscribers))
        return pub

    def subscription(
        self,
        msg_type: type,
        topic: str,
        receiver: Receiver,
        from_dds: Callable[[bytes], None] | None = None,
    ) -> Inlet:
        """A raw (serialized bytes) subscription of a step topic, delivered as ``receiver``
        (a step input, or stored bytes: binform_common.local_bus) and what DDS brings to
        ``from_dds`` (default: the receiver's), that start-up waits on for a publisher, and
        that must have no publisher besides this run's one (:class:`Guard`)."""
        guard = Guard(lambda data: self.foreign_message(topic, data), self.driver.one_writer)
        endpoints = self.host.endpoints
        qos = self.driver.step_qos
        sub = endpoints.subscription(self.node, msg_type, topic, qos, receiver, from_dds, guard)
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
        return self.host.endpoints.subscription(self.node, msg_type, topic, qos, control(callback))

    def timer(self, period_s: float, callback: Callable[[], None]) -> None:
        """``callback`` every ``period_s`` (wall clock), as :meth:`Host.callback`."""
        self.node.create_timer(period_s, self.host.callback(callback))

    def step_input(
        self,
        msg_type: type,
        topic: str,
        decode: Decode,
        check: Check = lambda value: None,
        initial: Any = None,
        from_values: FromValues | None = None,
    ) -> None:
        """An input that arrives once per step, stamped t_k: ``decode(data)`` gives
        (sec, nanosec, value), ``check(value)`` why the value is refused (binform_common.
        inputs). A message that does not decode or fails its check ends the run (RunError
        naming the topic) before anything uses it (:meth:`checked`); what is done with the
        value is the driver's (lockstep: gated by step k; realtime: held from ``initial``
        at t = 0). ``from_values``: the same (sec, nanosec, value) from the values a hosted
        publisher sends (``Outlet.send``: its codec's encode arguments), so that nothing is
        encoded or decoded between two nodes of one process (lockstep only)."""
        self.subscription(
            msg_type, topic, self.driver.input(topic, decode, check, initial, from_values)
        )

    def checked(
        self,
        topic: str,
        decode: Decode,
        check: Check,
        data: bytes,
    ) -> tuple[int, int, Any]:
        """(sec, nanosec, value) of a step input's message, or RunError naming the topic,
        what was wrong and (if any besides this run's) its publishers."""
        try:
            sec, nanosec, value = decode(data)
        except (ValueError, struct.error) as exc:
            raise RunError(
                f"{self.name}: {self.graph_name(topic)}: a message of {len(data)} bytes that is "
                f"not one of this run ({exc}){self.publishers_note(topic)}"
            ) from None
        problem = check(value)
        if problem is not None:
            raise self.refused(topic, problem)
        return sec, nanosec, value

    def refused(self, topic: str, problem: str) -> RunError:
        """The error of a step input whose value fails its check."""
        return RunError(
            f"{self.name}: {self.graph_name(topic)} carried {problem}; nothing was used"
            + self.publishers_note(topic)
        )

    def follow_sim_clock(self) -> None:
        """Subscribe to /clock and drive this node's ROS clock from it (sim time).

        This is what use_sim_time does, with a raw subscription: rclpy's TimeSource builds a
        Clock message and a Time object for every step, which cost a quarter of the step
        rate with six followers. Parameter files therefore set use_sim_time: false."""
        clock: Any = self.node.get_clock()  # rclpy's Clock; its ROS-time setters are untyped
        clock._set_ros_time_is_active(True)
        override = clock.set_ros_time_override
        unpack = _CLOCK.unpack_from
        follow = self.driver.clock_follower()

        def on_clock(data: bytes) -> None:
            sec, nanosec = unpack(data, 4)
            override(Time(seconds=sec, nanoseconds=nanosec))

        def on_clock_followed(data: bytes) -> None:
            sec, nanosec = unpack(data, 4)
            override(Time(seconds=sec, nanoseconds=nanosec))
            follow(sec * NS_PER_S + nanosec)  # type: ignore[misc]

        self.subscription(
            Clock, topics.CLOCK, step_input(on_clock if follow is None else on_clock_followed)
        )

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

    def graph_name(self, topic: str) -> str:
        """A run's topic as it is named on the graph (in this node's namespace)."""
        return self.node.resolve_topic_name(topics.relative(topic))

    def publishers_note(self, topic: str) -> str:
        """'; 2 publishers on TOPIC: /a (gid ..), /b (gid ..)' if the run's ``topic`` has
        more than the one publisher the run gives it (a foreign participant), else ''."""
        infos = self.node.get_publishers_info_by_topic(topics.relative(topic))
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
            f"; {len(infos)} publishers on {self.graph_name(topic)}: {named}: another run or "
            f"tool is on ROS_DOMAIN_ID {self.host.context.get_domain_id()}"
        )

    def foreign_publishers(self) -> list[str]:
        """The inputs with more than their one publisher, each with its publishers."""
        return [
            self.publishers_note(s.topic).removeprefix("; ")
            for s in self._inputs
            if s.publisher_count() > 1
        ]

    def foreign_message(self, topic: str, data: bytes) -> None:
        """A message DDS brought on ``topic`` while this run's publisher of it is hosted in
        this process, or while another participant publishes it too: maybe that one's,
        whatever it holds. RunError naming the topic and its publishers; nothing is used
        (the recorder leaves it out instead)."""
        kind = next((s.dds.msg_type for s in self._inputs if s.topic == topic), None)
        held = f" ({message_text(data, kind)})" if kind is not None else ""
        raise RunError(
            f"{self.name}: {self.graph_name(topic)}: a message of {len(data)} bytes{held} "
            f"that may be another participant's: another run "
            f"or tool publishes on this run's topics{self.publishers_note(topic)}; nothing "
            f"was used"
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

    def unready(self) -> str:
        """After the start-up barrier: what this node waits for before :meth:`begin` ('':
        nothing; the plant sim waits for every peer to announce itself)."""
        return ""

    def begin(self) -> None:
        """After the start-up barrier, once every hosted node is ready (:meth:`unready`),
        before the steps (the plant sim publishes step 0)."""

    def start(self) -> None:
        """After :meth:`begin`: realtime mode starts the node's timer."""
        self.driver.start()

    def finished(self) -> bool:
        """Done with the run: every step handled (realtime: the run's end time reached)."""
        return self.driver.finished()

    def progress(self) -> object:
        """Changes with every input taken (realtime: with simulation time)."""
        return self.driver.progress()

    def stalls_count(self) -> bool:
        """A wait now is a stall (not start-up)."""
        return self.k > 0

    def waiting_for(self) -> str:
        """What the node waits for (for timeouts and stall logs): lockstep, the inputs of
        step k not yet held."""
        return self.driver.waiting_for()

    def awaits(self) -> list[str]:
        """The topics the node waits for (reported with a stall: the launcher names their
        publishers)."""
        return self.driver.awaits()

    def end(self) -> None:
        """After spinning, before the acknowledgement wait and teardown (always called)."""
