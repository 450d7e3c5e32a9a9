"""The one seam through which every binform node makes its publishers and subscriptions,
with in-process delivery between the nodes of one process.

rclcpp has intra-process communication; rclpy has none, so without this every message
between two nodes of one component container goes through Fast DDS. With a local bus
(binform_common.local_bus; a container's default), a message published by a hosted node
goes to the other hosted nodes' subscriptions on its topic directly: the same bytes (or
message object), queued and handed over by the host's loop, never by a recursive call
chain. A step message can be sent as the values its codec encodes (``Outlet.send``): a
lockstep step input hosted alongside takes those values (``takes_values``), so nothing is
encoded or decoded between two nodes of one process; the bytes are made once, only if a
receiver of bytes (the recorder) or DDS needs them. DDS carries a message only while a
subscriber outside the process is matched (``binform topic echo``, a recorder or agents in
another process).

Every node still creates its real DDS publishers and subscriptions, so the ROS graph
(``binform node info``, ``binform topic info -v``, any rclpy participant) is exactly what it
is without the bus. The host's participant ignores its own endpoints
(``fastdds.ignore_local_endpoints``, binform_common.fastdds): DDS never delivers a
message between two of its nodes, so no subscription receives one twice, and DDS's matched
counts are those of other processes, to which the counts of the bus are added.

Endpoints are created with the run's topic names made relative (``/agent_1/odom`` as
``agent_1/odom``, binform_common.topics.relative), so ROS resolves them in the node's
namespace: a run under ``--namespace team_a`` is on /team_a/agent_1/odom, /team_a/clock.
Everything else a node does (its inputs, checks, messages) uses the run's names.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.subscription import Subscription

from binform_common.local_bus import LocalBus, Receiver
from binform_common.topics import relative


class Outlet:
    """A node's publisher: to the hosted subscriptions on its topic through the bus, and
    through DDS while a subscriber in another process is matched (always without a bus, and
    always when ``latched``: a transient-local writer keeps what it sent for subscribers that
    match later, such as the plant sim's reader of /binform/ready in another container)."""

    def __init__(self, dds: Publisher, bus: LocalBus | None, latched: bool = False) -> None:
        self.dds = dds
        self.topic_name: str = dds.topic_name
        self._bus = bus
        self._local = bus.receivers[self.topic_name] if bus is not None else []
        self._latched = latched
        # publish(message); send(encode, *values): the message encode(*values), given as
        # values to the hosted subscriptions that take them (no CDR between hosted nodes)
        self.publish: Callable[[Any], None] = dds.publish
        self.send: Callable[..., None] = self._send_remote
        self._route(bus is None or latched or dds.get_subscription_count() > 0)

    def _route(self, remote: bool) -> None:
        """``publish`` and ``send``: rclpy's own call without a bus (nothing in between);
        the bus alone while nobody outside the process subscribes (not ``remote``); else
        both."""
        if self._bus is not None:
            self.publish = self._publish if remote else partial(self._bus.post_to, self._local)
            self.send = self._send_both if remote else self._send_local

    def _send_remote(self, encode: Callable[..., bytes], *values: Any) -> None:
        """``send`` without a bus: publish ``encode(*values)``."""
        self.dds.publish(encode(*values))

    def _send_local(self, encode: Callable[..., bytes], *values: Any) -> None:
        self._bus.post_values(self._local, encode, values)  # type: ignore[union-attr]

    def _send_both(self, encode: Callable[..., bytes], *values: Any) -> None:
        data = encode(*values)
        self._bus.post_values(self._local, encode, values, data)  # type: ignore[union-attr]
        self.dds.publish(data)

    def on_matched(self, status: Any) -> None:
        """DDS's matched event: whether anyone outside the process now subscribes."""
        self._route(self._latched or status.current_count > 0)

    def refresh(self) -> None:
        """Re-read DDS's matched count (after the start-up barrier)."""
        if self._bus is not None:
            self._route(self._latched or self.dds.get_subscription_count() > 0)

    def _publish(self, message: Any) -> None:
        self._bus.post_to(self._local, message)  # type: ignore[union-attr]
        self.dds.publish(message)

    def subscription_count(self) -> int:
        """Matched subscriptions: the hosted ones and those DDS matched in other processes."""
        return len(self._local) + self.dds.get_subscription_count()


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
    """Every publisher and subscription of a host's nodes, made through the bus if any."""

    def __init__(self, bus: LocalBus | None) -> None:
        self.bus = bus
        self.outlets: list[Outlet] = []
        self.watched: list[Inlet] = []  # one-writer subscriptions (subscription's one_writer)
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
        callback: Callable[[Any], None],
        qos: QoSProfile,
        raw: bool,
        on_dds: Callable[[Callable[[Any], None]], Callable[[Any], None]] = lambda c: c,
        foreign: Callable[[Any], None] | None = None,
        one_writer: bool = False,
        takes_values: Callable[[tuple[Any, ...]], None] | None = None,
        stores: Callable[[bytes], None] | None = None,
    ) -> Inlet:
        """``callback`` for every message; those DDS brings are handed to ``on_dds(callback)``
        (the host's wake-up after an executor callback). With ``foreign``, a topic with one
        publisher per run: while that publisher is hosted here, DDS can only bring another
        participant's messages (never a hosted node's), and they go to ``foreign`` instead;
        with ``one_writer`` too, so does every message DDS brings once the topic is crowded
        (:meth:`Inlet.look`, on each such message and every WATCH_S): rclpy gives a message
        no publisher GID, but DDS delivers no writer's data before it matched that writer.
        With ``takes_values``, what a hosted publisher sends as values (:meth:`Outlet.send`)
        goes there instead of being encoded for ``callback``; with ``stores`` (a raw
        subscription), what a hosted publisher sends goes there serialized, at once
        (``Receiver.stores``: the recorder's batches)."""
        bus = self.bus
        from_dds = callback
        inlet: Inlet | None = None
        if foreign is not None and (bus is not None or one_writer):
            name = node.resolve_topic_name(relative(topic))

            def from_dds(message: Any) -> None:
                if one_writer and inlet is not None:
                    inlet.look()
                hosted = bus is not None and bus.publishers[name] > 0
                crowded = inlet is not None and inlet.crowded
                (foreign if hosted or crowded else callback)(message)

        dds = node.create_subscription(msg_type, relative(topic), on_dds(from_dds), qos, raw=raw)
        if bus is not None:
            receiver = Receiver(callback, _convert(raw, msg_type), raw, takes_values, stores)
            bus.receivers[dds.topic_name].append(receiver)
        inlet = Inlet(dds, bus, node, topic)
        if one_writer and foreign is not None:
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


def _convert(raw: bool, msg_type: type) -> Callable[[Any], Any]:
    """What turns a posted message of the other form (a message object, or serialized
    bytes) into the form a subscription takes: bytes if ``raw``, else a ``msg_type``."""
    if raw:
        return serialize_message
    return lambda data: deserialize_message(data, msg_type)
