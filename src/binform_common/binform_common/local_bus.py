"""In-process delivery between the nodes of one process: topics, receivers and a queue.

ROS-free: the host (binform_common.ros.host) drains the queue in its loop;
binform_common.ros.transport makes the endpoints that use it (and walks one step's messages
through both). A hosted subscription is a :class:`Receiver` of one of three delivery kinds:

- :data:`STEP_INPUT`: a node's per-step input. Queued; it takes the serialized message, or,
  when the publisher sends values (:meth:`LocalBus.post_values`) and it has ``take_values``,
  those values, never encoded for it.
- :data:`STORED_BYTES`: a subscription that only stores the serialized message (the
  recorder's lists, written to the bag in batches). Handed the bytes at once, not queued:
  it cannot publish, so no chain can start there, and no Python frame is made per message.
- :data:`CONTROL`: a control topic (/binform/ready, /binform/recorded). Queued; it takes
  message objects.

Messages are handed over in the order they were posted, each to every receiver of its topic
(in the order the receivers were added); a delivery that publishes more queues it behind,
so a chain of nodes never becomes a chain of nested calls.
"""

from __future__ import annotations

import time
from collections import Counter, defaultdict, deque
from collections.abc import Callable
from typing import Any, NamedTuple

DRAIN_CHECK_EVERY = 64  # deliveries between two looks at the clock

STEP_INPUT = "step input"
STORED_BYTES = "stored bytes"
CONTROL = "control"


class Receiver(NamedTuple):
    """A hosted subscription of one delivery kind (``kind``: see the module): ``take`` gets
    each message in its form (bytes; a message object for CONTROL), ``take_values`` (a step
    input's only) the values a publisher sends instead, and ``convert`` turns a message
    posted in the other form into this one's (None: as posted; the transport sets it)."""

    kind: str
    take: Callable[[Any], None]
    take_values: Callable[[tuple[Any, ...]], None] | None = None
    convert: Callable[[Any], Any] | None = None


def step_input(
    take: Callable[[bytes], None],
    take_values: Callable[[tuple[Any, ...]], None] | None = None,
    convert: Callable[[Any], bytes] | None = None,
) -> Receiver:
    """A step input: queued, its bytes to ``take``, or values sent to ``take_values``."""
    return Receiver(STEP_INPUT, take, take_values, convert)


def stored_bytes(
    store: Callable[[bytes], None], convert: Callable[[Any], bytes] | None = None
) -> Receiver:
    """A receiver that only stores the bytes (e.g. a list's ``append``): at once, not queued."""
    return Receiver(STORED_BYTES, store, None, convert)


def control(take: Callable[[Any], None], convert: Callable[[bytes], Any] | None = None) -> Receiver:
    """A control topic's receiver: message objects, queued."""
    return Receiver(CONTROL, take, None, convert)


class LocalBus:
    """Topic -> its hosted receivers and publishers, and the queue of deliveries due."""

    def __init__(self) -> None:
        self.receivers: defaultdict[str, list[Receiver]] = defaultdict(list)
        self.publishers: Counter[str] = Counter()
        self.queue: deque[tuple[Callable[[Any], None], Any]] = deque()
        self.delivered = 0

    def post_to(self, receivers: list[Receiver], message: Any) -> None:
        """Deliver ``message`` as published (serialized bytes, or a message object) to each
        of ``receivers`` (a topic's list in ``receivers``, held by its publisher: no lookup
        per message)."""
        append, is_bytes = self.queue.append, type(message) is bytes
        for kind, take, _, convert in receivers:
            # bytes for a step input and a store, an object for a control receiver
            other_form = is_bytes if kind is CONTROL else not is_bytes
            form = convert(message) if other_form and convert is not None else message
            if kind is STORED_BYTES:
                take(form)
                self.delivered += 1
            else:
                append((take, form))

    def post_values(
        self,
        receivers: list[Receiver],
        encode: Callable[..., bytes],
        values: tuple[Any, ...],
        data: bytes | None = None,
    ) -> bytes | None:
        """Deliver a message that its publisher gives as ``values`` (``encode(*values)`` is
        its serialized form, ``data`` if already made): the values to each step input that
        takes them, the bytes, encoded at most once, to the others. Returns the bytes if
        they were made (for DDS: not encoded twice), else None."""
        append = self.queue.append
        for kind, take, take_values, convert in receivers:
            if take_values is not None:
                append((take_values, values))
                continue
            if data is None:
                data = encode(*values)
            if kind is STORED_BYTES:
                take(data)
                self.delivered += 1
            elif kind is CONTROL and convert is not None:
                append((take, convert(data)))
            else:
                append((take, data))
        return data

    def drain(self, stop: Callable[[], bool], deadline: float) -> int:
        """Hand over queued messages until the queue is empty or, looked at every
        DRAIN_CHECK_EVERY deliveries, ``stop()`` holds or the monotonic clock has passed
        ``deadline`` (so that the host still sees signals, timeouts and DDS; a stop() after
        every delivery cost 4 % of a run). Returns how many were handed over."""
        queue, take = self.queue, self.queue.popleft
        count = 0
        while queue:
            callback, message = take()
            callback(message)
            count += 1
            if not count % DRAIN_CHECK_EVERY and (stop() or time.monotonic() >= deadline):
                break
        self.delivered += count
        return count
