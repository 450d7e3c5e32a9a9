"""One rclpy process's scaffold, for every binform process (a run's host, the live view, the
graph tools): a private context without rclpy's signal handler, and a teardown that cannot
hang: rclpy's has been seen to spin forever in destroy_when_not_in_use (holding the GIL), so
faulthandler's C watchdog ends the process (exit 1, every thread's stack) if it has not
ended within its budget."""

from __future__ import annotations

import faulthandler
from collections.abc import Iterable
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

TEARDOWN_S = 10.0  # a teardown's budget after normal work


def ros_context(argv: list[str] | None = None, domain_id: int | None = None) -> Context:
    """A private rclpy context (``argv``: its ROS arguments), signals left to the process."""
    context = Context()
    rclpy.init(
        args=argv,
        context=context,
        domain_id=domain_id,
        signal_handler_options=SignalHandlerOptions.NO,
    )
    return context


def tear_down(
    context: Context, nodes: Iterable[Node], budget_s: float = TEARDOWN_S, executor: Any = None
) -> None:
    """Shut ``executor`` down (if any), destroy ``nodes`` and shut ``context`` down within
    ``budget_s`` (else faulthandler ends the process)."""
    faulthandler.dump_traceback_later(budget_s, exit=True)
    if executor is not None:
        executor.shutdown()
    for node in nodes:
        node.destroy_node()
    context.try_shutdown()
    faulthandler.cancel_dump_traceback_later()
