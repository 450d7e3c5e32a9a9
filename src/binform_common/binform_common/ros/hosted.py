"""The node protocol, written once: what a driver uses of its node (:class:`DrivenNode`),
what a node and its host use of its driver (:class:`Driver`), and what a host uses of the
nodes it hosts (:class:`HostedNode`). binform_common.ros.node.BinformNode is the one
implementation of both node sides; binform_common.ros.lockstep and binform_common.ros.
realtime implement the driver; the host's loop is binform_common.ros.host."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

from rclpy.node import Node
from rclpy.qos import QoSProfile

from binform_common.inputs import Check, Decode, FromValues
from binform_common.local_bus import Receiver
from binform_common.ros.errors import RunError
from binform_common.ros.transport import Outlet


class Driver(Protocol):
    """When a node's ``on_step`` runs, and what follows from its mode (chosen once, by the
    node's parameter ``mode``: lockstep, realtime, or realtime's observer, the recorder)."""

    step_qos: QoSProfile  # the QoS of its step topics
    one_writer: bool  # a step input has exactly one publisher, this run's (lockstep)
    watches_publishers: bool  # the host looks for foreign publishers while stepping
    brief_close: bool  # at the end, acknowledgements are waited for ACK_AFTER_STOP_S at most

    def input(
        self,
        topic: str,
        decode: Decode,
        check: Check,
        initial: Any = None,
        from_values: FromValues | None = None,
    ) -> Receiver:
        """The hosted delivery of a step input (binform_common.local_bus.step_input), whose
        ``take`` is also what DDS brings goes to."""
        ...

    def clock_follower(self) -> Callable[[int], None] | None:
        """What each /clock stamp (ns) is handed to besides the node's ROS clock, if any."""
        ...

    def start(self) -> None: ...

    def finished(self) -> bool: ...

    def progress(self) -> object: ...

    def waiting_for(self) -> str: ...

    def awaits(self) -> list[str]: ...

    def report(self) -> None:
        """At the end: what it measured, to the launcher (realtime's statistics)."""
        ...


class Host(Protocol):
    """What a node and its driver use of their host (binform_common.ros.host.Host)."""

    @property
    def stopping(self) -> bool: ...

    def callback(self, callback: Callable[..., None]) -> Callable[..., None]: ...


class DrivenNode(Protocol):
    """What a driver uses of its node (binform_common.ros.node.BinformNode)."""

    name: str
    node: Node
    dt_ns: int
    steps: int
    k: int
    stamp: tuple[int, int]

    @property
    def host(self) -> Host: ...

    def parameter(self, name: str, default: Any = None) -> Any: ...

    def control_publisher(self, msg_type: type, topic: str, qos: QoSProfile) -> Outlet: ...

    def checked(
        self, topic: str, decode: Decode, check: Check, data: bytes
    ) -> tuple[int, int, Any]:
        """(sec, nanosec, value) of a step input's message, or RunError."""
        ...

    def refused(self, topic: str, problem: str) -> RunError: ...

    def publishers_note(self, topic: str) -> str: ...

    def graph_name(self, topic: str) -> str: ...

    def on_step(self, values: list[Any]) -> None: ...

    def stepped(self) -> None: ...


class HostedNode(Protocol):
    """What a host uses of the nodes it spins."""

    name: str
    node: Node
    startup_timeout: float
    timeout: float
    expected: list[tuple[Outlet, int]]
    driver: Driver

    def unmatched(self) -> list[str]: ...

    def foreign_publishers(self) -> list[str]: ...

    def announce(self) -> None: ...

    def unready(self) -> str:
        """After every node announced itself: what it still waits for before its first step
        (the plant sim: every peer announced, every added node on the graph), or ''."""
        ...

    def begin(self) -> None: ...

    def start(self) -> None: ...

    def finished(self) -> bool: ...

    def progress(self) -> object: ...

    def stalls_count(self) -> bool: ...

    def waiting_for(self) -> str: ...

    def awaits(self) -> list[str]: ...

    def end(self) -> None: ...

    def take_pending(self) -> int: ...
