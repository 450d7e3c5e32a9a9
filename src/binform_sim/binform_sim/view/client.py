"""A minimal Foxglove WebSocket client (the ``websockets`` package): what the tests and the
view benchmark use to look at a live view the way the Foxglove app does.

Subprotocol: foxglove-sdk 0.30's server accepts ``foxglove.sdk.v1`` (and ``v1.1``) and
refuses the older name ``foxglove.websocket.v1`` (HTTP 400); the frames of ``sdk.v1`` are
those of the ``foxglove.websocket.v1`` specification.

Protocol, as far as used here: the server sends JSON text frames (``serverInfo``,
``advertise`` with the channels: id, topic, encoding, schemaName, schema, schemaEncoding);
the client sends ``{"op": "subscribe", "subscriptions": [{"id", "channelId"}]}``; the server
then sends binary frames: opcode 1 (message data: subscription id u32, log time u64,
payload), opcode 2 (time: u64), all little endian.
"""

from __future__ import annotations

import asyncio
import json
import struct
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import websockets

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA, TIME = 1, 2
_DATA = struct.Struct("<BIQ")
_TIME = struct.Struct("<BQ")


@dataclass
class Sample:
    """What a client saw: the advertised channels by topic, messages (log time, payload)
    per subscribed topic, and the server times broadcast."""

    server: dict[str, Any] = field(default_factory=dict)
    channels: dict[str, dict[str, Any]] = field(default_factory=dict)
    messages: dict[str, list[tuple[int, bytes]]] = field(default_factory=dict)
    times: list[int] = field(default_factory=list)

    def count(self) -> int:
        return sum(len(m) for m in self.messages.values())


async def _connect(url: str, timeout: float) -> Any:
    deadline = time.monotonic() + timeout
    while True:
        try:
            return await websockets.connect(
                url, subprotocols=[websockets.Subprotocol(SUBPROTOCOL)], max_size=None
            )
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.2)


def _handle(sample: Sample, frame: str | bytes, subscribed: dict[int, str]) -> None:
    if isinstance(frame, str):
        doc = json.loads(frame)
        if doc.get("op") == "serverInfo":
            sample.server = doc
        elif doc.get("op") == "advertise":
            for channel in doc["channels"]:
                sample.channels[channel["topic"]] = channel
        return
    if frame[0] == MESSAGE_DATA:
        _, sub_id, log_time = _DATA.unpack_from(frame)
        topic = subscribed.get(sub_id)
        if topic is not None:
            sample.messages.setdefault(topic, []).append((log_time, bytes(frame[_DATA.size :])))
    elif frame[0] == TIME:
        sample.times.append(_TIME.unpack_from(frame)[1])


async def _watch(
    url: str,
    topics: Iterable[str] | None,
    enough: Any,
    timeout: float,
    stop: threading.Event | None = None,
) -> Sample:
    """Connect, wait for the wanted channels to be advertised, subscribe, and receive
    until ``enough(sample)`` (or ``stop`` is set, or ``timeout`` passes)."""
    sample = Sample()
    deadline = time.monotonic() + timeout
    subscribed: dict[int, str] = {}
    wanted = None if topics is None else set(topics)
    async with await _connect(url, timeout) as ws:
        while time.monotonic() < deadline and not (stop is not None and stop.is_set()):
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=0.2)
            except TimeoutError:
                frame = None
            except websockets.ConnectionClosed:  # the server stopped: what came is the sample
                break
            if frame is not None:
                _handle(sample, frame, subscribed)
            ready = set(sample.channels) if wanted is None else wanted & set(sample.channels)
            new = sorted(ready - set(subscribed.values()))
            if new and (wanted is None or ready == wanted):
                subs = []
                for topic in new:
                    sub_id = len(subscribed) + 1
                    subscribed[sub_id] = topic
                    subs.append({"id": sub_id, "channelId": sample.channels[topic]["id"]})
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            if enough(sample):
                break
    return sample


def sample(url: str, topics: Iterable[str], per_topic: int = 3, timeout: float = 30.0) -> Sample:
    """Subscribe to ``topics`` and receive until each holds ``per_topic`` messages (or
    ``timeout``): the caller checks what arrived."""
    wanted = list(topics)

    def enough(s: Sample) -> bool:
        return all(len(s.messages.get(t, [])) >= per_topic for t in wanted)

    return asyncio.run(_watch(url, wanted, enough, timeout))


class Watcher:
    """A client in a background thread subscribed to ``topics`` (None: every channel)
    until :meth:`stop`."""

    def __init__(
        self, url: str, topics: Iterable[str] | None = None, timeout: float = 600.0
    ) -> None:
        self.stop_event = threading.Event()
        self.result: Sample | None = None
        self.error: BaseException | None = None

        def run() -> None:
            try:
                self.result = asyncio.run(
                    _watch(url, topics, lambda s: False, timeout, self.stop_event)
                )
            except BaseException as exc:  # reported by stop()
                self.error = exc

        self.thread = threading.Thread(target=run, daemon=True)
        self.thread.start()

    def stop(self) -> Sample:
        self.stop_event.set()
        self.thread.join(timeout=10)
        if self.error is not None:
            raise self.error
        assert self.result is not None
        return self.result
