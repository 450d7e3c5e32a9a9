"""The one seam through which every binform node makes its publishers and subscriptions,
with in-process delivery between the nodes of one process.

rclcpp has intra-process communication; rclpy has none, so without this every message
between two nodes of one component container goes through Fast DDS. With a local bus
(binform_common.local_bus; a container's default), a message published by a hosted node
goes to the other hosted nodes' subscriptions on its topic directly, queued and handed over
by the host's loop, never by a recursive call chain. DDS carries a message only while a
subscriber outside the process is matched (``binform topic echo``, a recorder or agents in
another process).

Three delivery kinds (binform_common.local_bus): a **step input** (a node's per-step input:
the values a hosted publisher sends, or bytes), **stored bytes** (the recorder: the bytes
appended to its batch at once) and **control** (/binform/ready, /binform/recorded: message
objects). An :class:`Outlet`'s route is data: the bus's list of its topic's hosted
receivers (``local``) and whether DDS must carry it too (``remote``: someone outside the
process is matched, the topic is latched, or there is no bus), updated by DDS's matched
event; ``publish`` and ``send`` read both on every message.

One step's messages, in one container (``--placement single``), at step k:

1. The plant sim publishes step k (``PlantSimNode.publish_step``): per agent
   ``Outlet.send(odom_codec.encode, sec, nanosec, position, velocity)``. ``local`` holds the
   sensor's step input (it takes values) and the recorder's stored bytes: ``LocalBus.
   post_values`` queues (the sensor's ``take_values``, the values), encodes the message once
   and appends the bytes to the recorder's batch; with ``remote`` false nothing goes to DDS.
   /clock is ``Outlet.publish(bytes)``: ``LocalBus.post_to`` queues the bytes for every
   follower's step input.
2. The host's loop (``Host._wait``) drains the queue (``LocalBus.drain``): the sensor's
   ``take_values`` is its lockstep input (``LockstepDriver.input``'s ``receive_values``):
   the node's ``from_values`` picks (sec, nanosec, value), its check runs, ``take`` holds the
   value for step k; once every pose of step k is held, ``SensorNode.on_step`` sends each
   edge's sign the same way (queued behind, not nested).
3. Each agent's inputs of step k complete likewise, and ``AgentNode.on_step`` sends its
   commands; the plant's ``on_step`` integrates once it holds all of them, and ``stepped``
   publishes step k+1.
4. The recorder's batches are written (``RecorderNode.flush``) when its progress is read
   (the host's loop, its report timer); its report on /binform/recorded is a control
   message: over DDS (latched) and, in the container, queued for the plant sim's control
   receiver, which lets the plant run at most ``max_lead`` steps ahead.

Per node (``--placement per-node``) there is no bus: ``local`` is empty and ``remote``
true, ``send`` encodes and publishes over DDS; in the receiving process the executor calls
the subscription's DDS callback (``Host.callback``: a failure kept, the loop woken), which
is the same step input's ``take`` with the bytes (``LockstepDriver.input``'s ``receive``:
the node decodes and checks them), and the steps go on as above.

Every node still creates its real DDS publishers and subscriptions, so the ROS graph
(``binform node info``, ``binform topic info -v``, any rclpy participant) is exactly what it
is without the bus. The host's participant ignores its own endpoints
(``fastdds.ignore_local_endpoints``, binform_common.fastdds): DDS never delivers a
message between two of its nodes, so no subscription receives one twice, and DDS's matched
counts are those of other processes, to which the counts of the bus are added. So what DDS
brings on a topic whose publisher is hosted here is another participant's (a
:class:`Guard` sends it to ``foreign``).

Endpoints are created with the run's topic names made relative (``/agent_1/odom`` as
``agent_1/odom``, binform_common.topics.relative), so ROS resolves them in the node's
namespace: a run under ``--namespace team_a`` is on /team_a/agent_1/odom, /team_a/clock.
Everything else a node does (its inputs, checks, messages) uses the run's names.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.subscription import Subscription

from binform_common.local_bus import CONTROL, LocalBus, Receiver
from binform_common.topics import relative

Wake = Callable[[Callable[..., None]], Callable[..., None]]  # the host's executor callback


class Outlet:
    """A node's publisher: to the hosted subscriptions on its topic through the bus
    (``local``), and through DDS while ``remote``: always without a bus, always when
    ``latched`` (a transient-local writer keeps what it sent for subscribers that match
    later, such as the plant sim's reader of /binform/ready in another container), else
    while a subscriber in another process is matched."""

    def __init__(self, dds: Publisher, bus: LocalBus | None, latched: bool = False) -> None:
        self.dds = dds
        self.topic_name: str = dds.topic_name
        self._bus = bus
        self._latched = latched or bus is None
        # the route: the bus's list of this topic's hosted receivers (the same list, which
        # grows as they are made), and whether DDS carries the messages too
        self.local: list[Receiver] = bus.receivers[self.topic_name] if bus is not None else []
        self.remote = self._latched or dds.get_subscription_count() > 0

    def publish(self, message: Any) -> None:
        """Publish ``message`` (serialized bytes or a message object)."""
        if self.local:
            self._bus.post_to(self.local, message)  # type: ignore[union-attr]
        if self.remote:
            self.dds.publish(message)

    def send(self, encode: Callable[..., bytes], *values: Any) -> None:
        """Publish the message ``encode(*values)``, given as values to the hosted step inputs
        that take them (no CDR between hosted nodes) and encoded at most once."""
        data = None
        if self.local:
            data = self._bus.post_values(self.local, encode, values)  # type: ignore[union-attr]
        if self.remote:
            self.dds.publish(encode(*values) if data is None else data)

    def on_matched(self, status: Any) -> None:
        """DDS's matched event: whether anyone outside the process now subscribes."""
        self.remote = self._latched or status.current_count > 0

    def refresh(self) -> None:
        """Re-read DDS's matched count (after the start-up barrier)."""
        self.remote = self._latched or self.dds.get_subscription_count() > 0

    def subscription_count(self) -> int:
        """Matched subscriptions: the hosted ones and those DDS matched in other processes."""
        return len(self.local) + self.dds.get_subscription_count()


class Guard(NamedTuple):
    """A step topic that has exactly one publisher in the run. What DDS brings on it while
    that publisher is hosted here (DDS never brings a hosted node's own message) goes to
    ``foreign`` instead; with ``one_writer``, so does every message DDS brings once the topic
    is crowded (:meth:`Inlet.look`, on each such message and every WATCH_S): rclpy gives a
    message no publisher GID, but DDS delivers no writer's data before it matched that
    writer."""

    foreign: Callable[[bytes], None]
    one_writer: bool


class Inlet:
    """A node's subscription: DDS delivers what other processes publish, the bus what the
    host's own nodes publish."""

    def __init__(self, dds: Subscription, bus: LocalBus | None, node: Node, topic: str) -> None:
        self.dds = dds
        self.topic = topic  # the run's name of it (topic_name: the graph's, namespaced)
        self.topic_name: str = dds.topic_name
        self._bus = bus
        self._node = node
        self.crowded = False  # one_writer: a publisher other than the run's has been seen
        self._count = 0  # DDS's matched publishers when last looked
        self._writer: tuple[int, ...] | None = None  # the GID of the run's publisher

    def look(self) -> None:
        """Whenever DDS's count of matched publishers changes: more than one, or one that
        is not the first one seen (the run's left and another came), makes the topic
        crowded for good. Cheap while nothing changes (the count only)."""
        if self.crowded:
            return
        count = self.dds.get_publisher_count()
        if count == self._count:
            return
        if count > 1:
            self.crowded = True
        elif count == 1:
            infos = self._node.get_publishers_info_by_topic(self.topic_name)
            if not infos:  # the graph lags the match: look again next time
                return
            writer = tuple(infos[0].endpoint_gid)
            self._writer = self._writer or writer
            self.crowded = len(infos) > 1 or writer != self._writer
        self._count = count

    def publisher_count(self) -> int:
        """Matched publishers: the hosted ones and those DDS matched in other processes."""
        local = self._bus.publishers[self.topic_name] if self._bus is not None else 0
        return local + self.dds.get_publisher_count()


class Endpoints:
    """Every publisher and subscription of a host's nodes, made through the bus if any;
    ``wake`` makes each DDS callback an executor callback of the host (Host.callback)."""

    def __init__(self, bus: LocalBus | None, wake: Wake = lambda callback: callback) -> None:
        self.bus = bus
        self.wake = wake
        self.outlets: list[Outlet] = []
        self.watched: list[Inlet] = []  # one-writer subscriptions (Guard.one_writer)
        self._watching = False  # from the start-up barrier on (refresh)

    def publisher(self, node: Node, msg_type: type, topic: str, qos: QoSProfile) -> Outlet:
        bus = self.bus
        if bus is None:
            return Outlet(node.create_publisher(msg_type, relative(topic), qos), None)
        events = PublisherEventCallbacks(matched=lambda status: outlet.on_matched(status))
        dds = node.create_publisher(msg_type, relative(topic), qos, event_callbacks=events)
        outlet = Outlet(dds, bus, latched=qos.durability == DurabilityPolicy.TRANSIENT_LOCAL)
        bus.publishers[outlet.topic_name] += 1
        self.outlets.append(outlet)
        return outlet

    def subscription(
        self,
        node: Node,
        msg_type: type,
        topic: str,
        qos: QoSProfile,
        receiver: Receiver,
        from_dds: Callable[[Any], None] | None = None,
        guard: Guard | None = None,
    ) -> Inlet:
        """A subscription delivering as ``receiver`` says (its kind: binform_common.
        local_bus) what hosted publishers send; what DDS brings goes to ``from_dds``
        (default: the receiver's ``take``; the recorder writes those one at a time), through
        ``guard`` if given (:class:`Guard`). Raw (bytes) unless a control receiver."""
        bus = self.bus
        raw = receiver.kind is not CONTROL
        deliver = from_dds or receiver.take
        on_dds = deliver
        inlet: Inlet | None = None
        if guard is not None and (bus is not None or guard.one_writer):
            name = node.resolve_topic_name(relative(topic))
            foreign, one_writer = guard.foreign, guard.one_writer

            def guarded(message: Any) -> None:
                if one_writer and inlet is not None:
                    inlet.look()
                hosted = bus is not None and bus.publishers[name] > 0
                crowded = inlet is not None and inlet.crowded
                (foreign if hosted or crowded else deliver)(message)

            on_dds = guarded

        dds = node.create_subscription(msg_type, relative(topic), self.wake(on_dds), qos, raw=raw)
        if bus is not None:
            convert = serialize_message if raw else _deserializer(msg_type)
            bus.receivers[dds.topic_name].append(receiver._replace(convert=convert))
        inlet = Inlet(dds, bus, node, topic)
        if guard is not None and guard.one_writer:
            self.watched.append(inlet)
        return inlet

    def look(self) -> None:
        """Every one-writer inlet looks at its publishers (the host's loop, every WATCH_S: a
        lagging subscriber may take an intruder's messages only after the run's publisher
        left, when DDS counts one publisher again). Before the start-up barrier the start-up
        check refuses foreign publishers instead."""
        if self._watching:
            for inlet in self.watched:
                inlet.look()

    def refresh(self) -> None:
        """After the start-up barrier: re-read the outlets' matched counts; a topic whose
        publisher is hosted needs no watching (everything DDS brings on it is foreign)."""
        for outlet in self.outlets:
            outlet.refresh()
        bus = self.bus
        if bus is not None:
            self.watched = [i for i in self.watched if not bus.publishers[i.topic_name]]
        self._watching = True


def _deserializer(msg_type: type) -> Callable[[bytes], Any]:
    """What turns serialized bytes into a ``msg_type`` (a control receiver's form)."""
    return lambda data: deserialize_message(data, msg_type)
