"""What a host asks of the nodes it hosts (:class:`HostedNode`): the node API of
:mod:`binform_common.ros.node` as the host's loop (:mod:`binform_common.ros.host`) sees it."""

from __future__ import annotations

from typing import Protocol

from rclpy.node import Node

from binform_common.ros.realtime import RealtimeDriver
from binform_common.ros.transport import Outlet


class HostedNode(Protocol):
    """What a host uses of the nodes it spins (binform_common.ros.node.BinformNode)."""

    name: str
    mode: str
    node: Node
    startup_timeout: float
    timeout: float
    expected: list[tuple[Outlet, int]]
    realtime: RealtimeDriver | None

    def unmatched(self) -> list[str]: ...

    def foreign_publishers(self) -> list[str]: ...

    def announce(self) -> None: ...

    def begin(self) -> None: ...

    def start(self) -> None: ...

    def finished(self) -> bool: ...

    def progress(self) -> object: ...

    def stalls_count(self) -> bool: ...

    def waiting_for(self) -> str: ...

    def awaits(self) -> list[str]: ...

    def end(self) -> None: ...

    def take_pending(self) -> int: ...
