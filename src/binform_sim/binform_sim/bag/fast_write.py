"""A recorder's per-message write into rosbags' MCAP writer, at a cost that does not grow
with the number of topics.

rosbags' ``Writer.write`` first checks that the connection is one of its own by scanning
its list of connections (a dataclass comparison for each one before it: at N = 100 agents,
about 500 topics, that scan was 15 % of a one-container run), then its MCAP storage builds
each record in a fresh BytesIO. A recorder writes only to connections it added itself, so
:func:`message_writer` gives one function per connection that does what those two calls do
(rosbags 0.11: the storage's time range, channel statistics, the pending chunk's message
index and record, a full chunk closed through rosbags; the writer's counts and time range,
which metadata.yaml reports) with one struct pack. The bag is byte for byte the one
``Writer.write`` writes (tests/integration/test_bag_writer.py).
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

from rosbags.interfaces import Connection
from rosbags.rosbag2 import CompressionMode, Writer

_MESSAGE = struct.Struct("<BQHIQQ")  # opcode 0x05, record length, channel, sequence, 2 times
_MESSAGE_FIELDS = _MESSAGE.size - 9  # the record's fields before the data
CHUNK_BYTES = 2**20  # rosbags closes a chunk past this size


def message_writer(writer: Writer, connection: Connection) -> Callable[[int, bytes], None]:
    """``write(timestamp_ns, data)`` for one connection that ``writer`` (open, MCAP
    storage, no per-message compression) added."""
    if connection not in writer.connections:
        raise ValueError(f"{connection.topic}: not a connection of this writer")
    if writer.compression_mode == CompressionMode.MESSAGE:
        raise ValueError("per-message compression is written by Writer.write only")
    storage: Any = writer.storage  # rosbags' McapWriter; its attributes are not typed
    cid = connection.id
    pack = _MESSAGE.pack
    counts = writer.counts

    def write(timestamp: int, data: bytes) -> None:
        if timestamp < storage.message_start_time:
            storage.message_start_time = timestamp
        if timestamp > storage.message_end_time:
            storage.message_end_time = timestamp
        storage.channel_stats[cid] += 1
        chunk = storage.chunk
        if timestamp < chunk.message_start_time:
            chunk.message_start_time = timestamp
        if timestamp > chunk.message_end_time:
            chunk.message_end_time = timestamp
        bio = chunk.bio
        chunk.msgs[cid].append((timestamp, bio.tell()))
        bio.write(pack(0x05, _MESSAGE_FIELDS + len(data), cid, 0, timestamp, timestamp))
        bio.write(data)
        if bio.tell() > CHUNK_BYTES:
            storage.close_chunk()
        counts[cid] += 1
        if timestamp < writer.min_timestamp:
            writer.min_timestamp = timestamp
        if timestamp > writer.max_timestamp:
            writer.max_timestamp = timestamp

    return write
