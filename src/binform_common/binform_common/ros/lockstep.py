"""The lockstep protocol, and its driver: a node steps once it holds step k's inputs.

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
(transient local; binform_common.ros.barrier runs the barrier); the plant sim starts step 0
only when every expected node has announced.
A node whose inputs stop arriving for ``timeout_s`` ends the run with an error that names
what it was waiting for. Each node is done by itself after step K.

The driver (:class:`LockstepDriver`): a node declares its per-step inputs with
:meth:`binform_common.ros.node.BinformNode.step_input`; the driver checks that each message
is stamped with the current step t_k, holds its value, and once every input of step k is
held calls the node's ``on_step`` with the values in declaration order, then advances k.
Every node is driven by its callbacks; the QoS is binform_common.ros.qos's STEP_QOS.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from binform_common.inputs import Check, Decode, FromValues
from binform_common.local_bus import Receiver, step_input
from binform_common.ros.errors import RunError
from binform_common.ros.hosted import DrivenNode
from binform_common.ros.qos import STEP_QOS
from binform_common.stamps import stamp_of, step_of


class LockstepDriver:
    """Step k's inputs of one node, gathered: on_step once every one is held, stamped t_k."""

    step_qos = STEP_QOS
    one_writer = True
    watches_publishers = True  # discovery of a foreign participant may end after the barrier
    brief_close = False  # every subscriber acknowledges every step (within timeout_s)

    def __init__(self, node: DrivenNode) -> None:
        self.node = node
        self._topics: list[str] = []
        self._held: list[Any] = []
        self._pending = 0

    def input(
        self,
        topic: str,
        decode: Decode,
        check: Check,
        initial: Any = None,
        from_values: FromValues | None = None,
    ) -> Receiver:
        """A step input's delivery: its message, decoded and checked by the node
        (``BinformNode.checked``), and (with ``from_values``) the values a hosted publisher
        sends, checked alike; a message stamped with another step, or a second one in a
        step, ends the run (RunError naming the topic). ``initial`` is realtime's."""
        slot = len(self._topics)
        self._topics.append(topic)
        self._held.append(None)
        self._pending += 1
        node = self.node
        name, host, checked = node.name, node.host, node.checked
        shown = node.graph_name(topic)  # as named on the graph (in the run's namespace)

        def receive(data: bytes) -> None:
            if not host.stopping:  # no step after a stop (a container's recorder drains)
                take(*checked(topic, decode, check, data))

        def receive_values(values: tuple[Any, ...]) -> None:
            if not host.stopping:
                sec, nanosec, value = from_values(*values)  # type: ignore[misc]
                problem = check(value)
                if problem is not None:
                    raise node.refused(topic, problem)
                take(sec, nanosec, value)

        def take(sec: int, nanosec: int, value: Any) -> None:
            if (sec, nanosec) != node.stamp:
                raise RunError(
                    f"{name}: {shown} stamped step {step_of(sec, nanosec, node.dt_ns)}"
                    f" while at step {node.k}"
                    + (node.publishers_note(topic) or ": the lockstep protocol was broken")
                )
            held = self._held
            if held[slot] is not None:
                raise RunError(
                    f"{name}: {shown} arrived twice in step {node.k}" + node.publishers_note(topic)
                )
            held[slot] = value
            self._pending -= 1
            if not self._pending:
                self._held = [None] * len(held)
                self._pending = len(held)
                node.on_step(held)
                node.k += 1
                node.stamp = stamp_of(node.k, node.dt_ns)
                node.stepped()

        return step_input(receive, receive_values if from_values is not None else None)

    def clock_follower(self) -> Callable[[int], None] | None:
        """Nothing: lockstep's time is the step's stamp."""
        return None

    def report(self) -> None:
        """Nothing to report."""

    def start(self) -> None:
        """Nothing to start: the first step's inputs drive it."""

    def finished(self) -> bool:
        return self.node.k > self.node.steps

    def progress(self) -> object:
        return self.node.k, self._pending

    def waiting_for(self) -> str:
        return f"step {self.node.k}: " + ", ".join(self.awaits())

    def awaits(self) -> list[str]:
        """The inputs of this step not yet held."""
        return [t for t, v in zip(self._topics, self._held) if v is None]
