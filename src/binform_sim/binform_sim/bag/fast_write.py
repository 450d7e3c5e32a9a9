"""A recorder's per-message write into rosbags' MCAP writer, at a cost that does not grow
with the number of topics.

rosbags' ``Writer.write`` first checks that the connection is one of its own by scanning
its list of connections (a dataclass comparison for each one before it: at N = 100 agents,
about 500 topics, that scan was 15 % of a one-container run), then its MCAP storage builds
each record in a fresh BytesIO. A recorder writes only to connections it added itself, so
:func:`message_writer` gives one function per connection that does what those two calls do
(rosbags 0.11: the storage's time range, channel statistics, the pending chunk's message
index and record; the writer's counts and time range, which metadata.yaml reports) with one
struct pack, and closes a full chunk as rosbags' ``McapWriter.close_chunk`` does with each
channel's message index packed at once (rosbags writes two integers a call).
:func:`batch_writer` writes many messages of one connection in one call (the recorder's
batches of what hosted publishers handed over). The bag is byte for byte the one
``Writer.write`` writes in the same order (tests/integration/test_bag_writer.py).
"""

from __future__ import annotations

import struct
from collections import defaultdict
from collections.abc import Callable, Sequence
from io import BytesIO
from typing import Any

from rosbags.interfaces import Connection
from rosbags.rosbag2 import CompressionMode, Writer
from rosbags.rosbag2.storage_mcap import PendingChunk

_MESSAGE = struct.Struct("<BQHIQQ")  # opcode 0x05, record length, channel, sequence, 2 times
_MESSAGE_FIELDS = _MESSAGE.size - 9  # the record's fields before the data
CHUNK_BYTES = 2**20  # rosbags closes a chunk past this size


def _storage_of(writer: Writer, connection: Connection) -> Any:
    """rosbags' McapWriter of ``writer`` (its attributes are not typed), once ``connection``
    is known to be one that ``writer`` added and chunks (not messages) are compressed."""
    if connection not in writer.connections:
        raise ValueError(f"{connection.topic}: not a connection of this writer")
    if writer.compression_mode == CompressionMode.MESSAGE:
        raise ValueError("per-message compression is written by Writer.write only")
    return writer.storage


def message_writer(writer: Writer, connection: Connection) -> Callable[[int, bytes], None]:
    """``write(timestamp_ns, data)`` for one connection that ``writer`` (open, MCAP
    storage, no per-message compression) added."""
    storage = _storage_of(writer, connection)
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
            close_chunk(storage)
        counts[cid] += 1
        if timestamp < writer.min_timestamp:
            writer.min_timestamp = timestamp
        if timestamp > writer.max_timestamp:
            writer.max_timestamp = timestamp

    return write


BatchWrite = Callable[[Sequence[int], Sequence[bytes]], None]  # (timestamps, datas)


def batch_writer(writer: Writer, connection: Connection) -> BatchWrite:
    """``write_all(timestamps, datas)``: :func:`message_writer`'s ``write`` of each message
    in turn, the same bytes, with the time ranges and counts updated once per batch (the
    recorder's batches of what hosted publishers handed over)."""
    storage = _storage_of(writer, connection)
    cid = connection.id
    pack = _MESSAGE.pack
    counts = writer.counts

    def write_all(timestamps: Sequence[int], datas: Sequence[bytes]) -> None:
        if not datas:
            return
        low, high = min(timestamps), max(timestamps)
        storage.message_start_time = min(storage.message_start_time, low)
        storage.message_end_time = max(storage.message_end_time, high)
        writer.min_timestamp = min(writer.min_timestamp, low)
        writer.max_timestamp = max(writer.max_timestamp, high)
        chunk = storage.chunk
        index, position = chunk.msgs[cid], chunk.bio.tell()
        records: list[bytes] = []  # this chunk's, written at once
        first = 0  # the first message of the batch in this chunk
        for i, (timestamp, data) in enumerate(zip(timestamps, datas)):
            index.append((timestamp, position))
            records.append(pack(0x05, _MESSAGE_FIELDS + len(data), cid, 0, timestamp, timestamp))
            records.append(data)
            position += _MESSAGE.size + len(data)
            if position > CHUNK_BYTES:
                _add(storage, counts, cid, chunk, timestamps[first : i + 1], records)
                close_chunk(storage)
                chunk, first, records = storage.chunk, i + 1, []
                index, position = chunk.msgs[cid], chunk.bio.tell()
        if first < len(datas):
            _add(storage, counts, cid, chunk, timestamps[first:], records)

    return write_all


def _add(
    storage: Any,
    counts: Any,
    cid: int,
    chunk: Any,
    timestamps: Sequence[int],
    records: list[bytes],
) -> None:
    """One chunk's part of a batch: its records, time range and counts."""
    chunk.bio.write(b"".join(records))
    chunk.message_start_time = min(chunk.message_start_time, min(timestamps))
    chunk.message_end_time = max(chunk.message_end_time, max(timestamps))
    storage.channel_stats[cid] += len(timestamps)
    counts[cid] += len(timestamps)


def _string(text: str) -> bytes:
    data = text.encode()
    return struct.pack("<I", len(data)) + data


def _record(opcode: int, body: bytes) -> bytes:
    return struct.pack("<BQ", opcode, len(body)) + body


def close_chunk(storage: Any) -> None:
    """What rosbags' ``McapWriter.close_chunk`` writes (0.11: the chunk record, one message
    index record per channel, the chunk index kept for the summary), byte for byte."""
    chunk = storage.chunk
    data = chunk.bio.getvalue()
    start, end = chunk.message_start_time, chunk.message_end_time
    compressed = storage.compressor(data)
    compression = _string(storage.compression)
    body = struct.pack("<QQQI", start, end, len(data), 0) + compression
    body += struct.pack("<Q", len(compressed)) + compressed
    bio = storage.bio
    chunk_start = bio.tell()
    bio.write(_record(0x06, body))
    chunk_end = bio.tell()
    offsets: list[tuple[int, int]] = []
    for cid, msgs in chunk.msgs.items():
        offsets.append((cid, bio.tell()))
        flat = [value for message in msgs for value in message]
        index = struct.pack(f"<HI{len(flat)}Q", cid, 16 * len(msgs), *flat)
        bio.write(_record(0x07, index))
    entries = b"".join(struct.pack("<HQ", cid, offset) for cid, offset in offsets)
    summary = BytesIO()
    summary.write(
        struct.pack("<QQQQI", start, end, chunk_start, chunk_end - chunk_start, 10 * len(offsets))
    )
    summary.write(entries)
    summary.write(struct.pack("<Q", bio.tell() - chunk_end) + compression)
    summary.write(struct.pack("<QQ", len(compressed), len(data)))
    storage.chunks.append(summary)
    storage.chunk = PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))
