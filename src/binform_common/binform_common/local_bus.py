"""In-process delivery between the nodes of one process: topics, receivers and a queue.

ROS-free: the host (binform_common.ros.host) posts what a hosted node publishes and
drains the queue in its loop; binform_common.ros.transport makes the endpoints that use it.
Messages are handed over in the order they were posted, each to every receiver of its topic
(in the order the receivers were added); a delivery that publishes more queues it behind,
so a chain of nodes never becomes a chain of nested calls. A receiver that only stores what
it is given (``stores``: the recorder's lists, written to the bag in batches) is handed the
message at once instead: it cannot publish, so no chain can start there.
"""

from __future__ import annotations

import time
from collections import Counter, defaultdict, deque
from collections.abc import Callable
from typing import Any, NamedTuple

DRAIN_CHECK_EVERY = 64  # deliveries between two looks at the clock


class Receiver(NamedTuple):
    """A hosted subscription: its callback and what turns a posted message into the form
    it takes (None: as posted); with ``takes_bytes`` set, ``form`` only for a message that
    is not already in that form (bytes, or not bytes). With ``takes_values``, what a
    publisher that sends values (:meth:`LocalBus.post_values`) hands over instead: its
    encode arguments, never encoded for it. With ``stores``, the serialized message is
    handed to it when posted, not queued (a callback that only stores it, e.g. a list's
    ``append``: no Python frame per message)."""

    callback: Callable[[Any], None]
    form: Callable[[Any], Any] | None = None
    takes_bytes: bool | None = None
    takes_values: Callable[[tuple[Any, ...]], None] | None = None
    stores: Callable[[bytes], None] | None = None


class LocalBus:
    """Topic -> its hosted receivers and publishers, and the queue of deliveries due."""

    def __init__(self) -> None:
        self.receivers: defaultdict[str, list[Receiver]] = defaultdict(list)
        self.publishers: Counter[str] = Counter()
        self.queue: deque[tuple[Callable[[Any], None], Any]] = deque()
        self.delivered = 0

    def post_to(self, receivers: list[Receiver], message: Any) -> None:
        """Queue ``message`` for each of ``receivers`` (a topic's list in ``receivers``,
        held by its publisher: no lookup per message)."""
        append, is_bytes = self.queue.append, type(message) is bytes
        for callback, form, takes_bytes, _, stores in receivers:
            same = form is None or takes_bytes is is_bytes
            converted = message if same else form(message)  # type: ignore[misc]
            if stores is not None:  # a raw receiver: converted is bytes
                stores(converted)
                self.delivered += 1
            else:
                append((callback, converted))

    def post_values(
        self,
        receivers: list[Receiver],
        encode: Callable[..., bytes],
        values: tuple[Any, ...],
        data: bytes | None = None,
    ) -> None:
        """Queue a message that its publisher gives as ``values`` (``encode(*values)`` is
        its serialized form, ``data`` if already made): the values to each receiver that
        takes them, the bytes, encoded at most once, to the others."""
        append = self.queue.append
        for callback, form, takes_bytes, takes_values, stores in receivers:
            if takes_values is not None:
                append((takes_values, values))
                continue
            if data is None:
                data = encode(*values)
            same = form is None or takes_bytes is True
            converted = data if same else form(data)  # type: ignore[misc]
            if stores is not None:  # a raw receiver: the bytes as they are
                stores(converted)
                self.delivered += 1
            else:
                append((callback, converted))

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
