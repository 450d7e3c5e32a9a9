"""The start-up barrier of a host's nodes (the lockstep protocol's start-up:
binform_common.ros.lockstep). Every node waits until each of its publishers has its expected
subscribers and each of its subscriptions has a publisher; then the host refuses foreign
publishers of the run's topics, and each node announces itself on /binform/ready; then the
host waits until every node is ready to begin (:meth:`HostedNode.unready`: the plant sim
waits for every peer's announcement and every added node), and begins and starts each."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Protocol

from binform_common.ros.hosted import HostedNode
from binform_common.ros.transport import Endpoints


class Host(Protocol):
    """What the barrier uses of its host (binform_common.ros.host.Host)."""

    nodes: list[HostedNode]
    endpoints: Endpoints
    log: Any
    watch_publishers: bool

    @property
    def stopping(self) -> bool: ...

    def spin_until(
        self, done: Callable[[], bool], timeout: float | None, waiting_for: Callable[[], str]
    ) -> None: ...

    def check_foreign_publishers(self) -> None: ...


def _listed(what: str, problems: list[tuple[str, str]]) -> str:
    return what + "; ".join(f"{name}: {problem}" for name, problem in problems if problem)


def start_up(host: Host) -> bool:
    """Run the barrier; False if a stop signal came meanwhile (nothing begun then)."""
    nodes = host.nodes
    startup = max(n.startup_timeout for n in nodes)
    started = time.monotonic()
    host.spin_until(
        lambda: not any(n.unmatched() for n in nodes),
        startup,
        lambda: _listed("discovery: ", [(n.name, "; ".join(n.unmatched())) for n in nodes]),
    )
    if host.stopping:
        return False
    host.check_foreign_publishers()
    # Discovery of a foreign participant may finish after the barrier: checked again every
    # FOREIGN_CHECK_S while stepping, where the drivers say so (lockstep only: in realtime
    # mode a restarted node's predecessor may still be listed for a moment).
    host.watch_publishers = all(n.driver.watches_publishers for n in nodes)
    host.endpoints.refresh()
    for node in nodes:
        node.announce()
    host.log.info(f"matched after {time.monotonic() - started:.2f} s")
    waiting = [n for n in nodes if n.unready()]  # looked at after every callback: few
    host.spin_until(
        lambda: not any(n.unready() for n in waiting),
        startup,
        lambda: "; ".join(n.unready() for n in waiting if n.unready()),
    )
    if host.stopping:
        return False
    for node in nodes:
        node.begin()
        if host.stopping:
            return False
        node.start()
    return True
