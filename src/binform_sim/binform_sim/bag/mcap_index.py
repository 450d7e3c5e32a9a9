"""Every message of an indexed MCAP file, per topic, without a per-message Python loop.

A bag written by rosbags' MCAP writer has a MessageIndex record per channel after each chunk
(the record offset of each of the channel's messages inside the chunk's uncompressed records)
and a summary section whose ChunkIndex records say where each chunk and its MessageIndex
records are (https://mcap.dev/spec). With that the position of every Message record is known
from the indexes alone (one small Python step per chunk and channel), the records' headers
are checked and their payloads gathered with numpy: from a memory map of the file for
uncompressed chunks, from each chunk decompressed in turn for zstd or lz4 chunks (one chunk
in memory at a time besides what is gathered).

Only what can be read *exactly* as rosbags' reader reads it is read here: anything else
(no summary, another compression, a topic whose messages differ in size, an index that does
not account for every message, ...) raises :class:`Unsupported`, and the caller reads the
file with rosbags instead. Order within a topic is rosbags' order: by log time, ties in file
order.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import lz4.frame
import numpy as np
from backports import zstd
from numpy.typing import NDArray

from binform_sim.bag.mcap_summary import (
    MAGIC,
    OP_CHUNK,
    OP_MESSAGE,
    OP_MESSAGE_INDEX,
    Channel,
    Cursor,
    Summary,
    Unsupported,
    memmap,
    read_summary,
)

__all__ = [
    "MAGIC",
    "Channel",
    "TopicMessages",
    "Unsupported",
    "memmap",
    "read_summary",
    "read_topics",
]

# Message record: opcode (1) + record length (8) + channel_id (2) + sequence (4) + log_time (8)
# + publish_time (8), then the payload.
MESSAGE_HEADER = 1 + 8 + 2 + 4 + 8 + 8
MESSAGE_FIELDS = MESSAGE_HEADER - 9  # record length = MESSAGE_FIELDS + payload length

_HEADER = np.dtype(
    [
        ("opcode", "u1"),
        ("length", "<u8"),
        ("channel", "<u2"),
        ("sequence", "<u4"),
        ("log_time", "<u8"),
        ("publish_time", "<u8"),
    ]
)
assert _HEADER.itemsize == MESSAGE_HEADER


DECOMPRESS: dict[str, Callable[[bytes], bytes]] = {
    "": lambda data: data,
    "zstd": zstd.decompress,
    "lz4": lz4.frame.decompress,
}


@dataclass
class TopicMessages:
    """A topic's messages: ``data[k]`` is the payload of the k-th, logged at ``log_time[k]``."""

    data: NDArray[np.uint8]  # (messages, size)
    log_time: NDArray[np.int64]  # (messages,) ns


def _records(mm: NDArray[np.uint8], dtype: np.dtype[Any]) -> NDArray[np.void]:
    """One ``dtype`` item starting at every byte of the file (a view: item k starts at byte
    k), so that fancy indexing with file offsets gathers whole records with one copy each."""
    return np.ndarray(
        shape=(mm.shape[0] - dtype.itemsize + 1,), dtype=dtype, buffer=mm, strides=(1,)
    )


@dataclass
class _Chunk:
    """One chunk with messages of the wanted channels: where its records are, and for each
    such channel the offsets of its Message records within the (uncompressed) records."""

    number: int  # the chunk's place in file order
    records: int  # file offset of the records (compressed or not)
    compressed_size: int
    uncompressed_size: int
    compression: str
    crc: int
    start_time: int
    end_time: int
    within: dict[int, NDArray[np.int64]]  # channel id -> record offsets within the records


@dataclass
class _Located:
    """Indexed messages of the wanted channels in one buffer (the file's memory map, or one
    decompressed chunk), chunk by chunk, each chunk's channels in turn: each Message record's
    offset in the buffer, its ordering key (chunk number, offset within the chunk), channel
    and chunk; per chunk the end of its records and its log-time range."""

    position: NDArray[np.int64]
    key: NDArray[np.int64]
    channel: NDArray[np.int64]
    chunk: NDArray[np.intp]
    records_end: NDArray[np.int64]
    start_time: NDArray[np.int64]
    end_time: NDArray[np.int64]


KEY_STRIDE = 2**40  # ordering key = chunk number * KEY_STRIDE + offset within the chunk


def _chunks(mm: NDArray[np.uint8], summary: Summary, wanted: set[int]) -> list[_Chunk]:
    """The chunks holding wanted channels, checked against their index, with the record
    offsets of those channels' messages from the MessageIndex records (one numpy read per
    chunk and channel)."""
    size = mm.shape[0]
    found: list[_Chunk] = []
    for number, chunk in enumerate(summary.chunks):
        if chunk.compression not in DECOMPRESS:
            raise Unsupported(f"chunk compression {chunk.compression!r} at {chunk.offset}")
        present = sorted(wanted & chunk.message_index_offsets.keys())
        if not present:
            continue
        if chunk.offset + chunk.length > size:
            raise Unsupported(f"chunk at {chunk.offset} runs past the end of the file")
        head = Cursor(bytes(mm[chunk.offset : chunk.offset + min(chunk.length, 1024)]))
        if head.take(1)[0] != OP_CHUNK or head.u64() != chunk.length - 9:
            raise Unsupported(f"no chunk record at {chunk.offset}")
        start, end, uncompressed, crc = head.u64(), head.u64(), head.u64(), head.u32()
        compression, compressed = head.string(), head.u64()
        records = chunk.offset + head.pos
        if (
            (start, end, uncompressed, compression, compressed)
            != (
                chunk.start_time,
                chunk.end_time,
                chunk.uncompressed_size,
                chunk.compression,
                chunk.compressed_size,
            )
            or records + compressed > chunk.offset + chunk.length
            or end >= 2**63
            or (compression == "" and compressed != uncompressed)
            or uncompressed >= KEY_STRIDE
        ):
            raise Unsupported(f"chunk at {chunk.offset} disagrees with its index")
        within: dict[int, NDArray[np.int64]] = {}
        for cid in present:
            at = chunk.message_index_offsets[cid]
            rec = Cursor(bytes(mm[at : at + 15]))
            if rec.take(1)[0] != OP_MESSAGE_INDEX:
                raise Unsupported(f"no message index at {at}")
            length, channel, count = rec.u64(), rec.u16(), rec.u32()
            if channel != cid or length != 6 + count or count % 16 or at + 9 + length > size:
                raise Unsupported(f"bad message index at {at}")
            offsets = mm[at + 15 : at + 15 + count].view("<u8")[1::2]
            if offsets.size and int(offsets.max()) + MESSAGE_HEADER > uncompressed:
                raise Unsupported(f"message index at {at} points past its chunk")
            within[cid] = offsets.astype(np.int64)
        found.append(
            _Chunk(number, records, compressed, uncompressed, compression, crc, start, end, within)
        )
    return found


def _records_of(mm: NDArray[np.uint8], chunk: _Chunk) -> NDArray[np.uint8]:
    """A chunk's records: a view of the file, or the chunk decompressed (CRC checked)."""
    stored = mm[chunk.records : chunk.records + chunk.compressed_size]
    if chunk.compression == "":
        records = stored
    else:
        try:
            data = DECOMPRESS[chunk.compression](stored.tobytes())
        except Exception as exc:  # each library raises its own error type
            raise Unsupported(f"chunk at {chunk.records} does not decompress: {exc}") from exc
        if len(data) != chunk.uncompressed_size:
            raise Unsupported(f"chunk at {chunk.records} decompresses to the wrong size")
        records = np.frombuffer(data, dtype=np.uint8)
    if chunk.crc and zlib.crc32(records.data) != chunk.crc:
        raise Unsupported(f"chunk at {chunk.records} fails its CRC")
    return records


def _locate(chunks: list[_Chunk], base: list[int]) -> _Located:
    """:class:`_Located` of ``chunks`` whose records start at ``base`` in their buffer."""
    position, key, channel, chunk_of = [], [], [], []
    for n, (chunk, start) in enumerate(zip(chunks, base)):
        for cid, within in chunk.within.items():
            position.append(within + start)
            key.append(within + chunk.number * KEY_STRIDE)
            channel.append(np.full(within.size, cid, dtype=np.int64))
            chunk_of.append(np.full(within.size, n, dtype=np.intp))

    def join(parts: list[NDArray[Any]], dtype: type) -> NDArray[Any]:
        return np.concatenate(parts) if parts else np.zeros(0, dtype=dtype)

    return _Located(
        join(position, np.int64),
        join(key, np.int64),
        join(channel, np.int64),
        join(chunk_of, np.intp),
        np.array([b + c.uncompressed_size for c, b in zip(chunks, base)], dtype=np.int64),
        np.array([c.start_time for c in chunks], dtype=np.int64),
        np.array([c.end_time for c in chunks], dtype=np.int64),
    )


def _batches(
    mm: NDArray[np.uint8], chunks: list[_Chunk]
) -> Iterator[tuple[NDArray[np.uint8], _Located]]:
    """(buffer, located messages): every uncompressed chunk at once over the memory map, then
    each compressed chunk on its own, decompressed (one chunk in memory at a time)."""
    plain = [c for c in chunks if c.compression == ""]
    if plain:
        yield mm, _locate(plain, [c.records for c in plain])
    for chunk in chunks:
        if chunk.compression != "":
            yield _records_of(mm, chunk), _locate([chunk], [0])


def read_topics(
    path: Path, select: Callable[[Channel], bool] | None = None
) -> dict[str, TopicMessages]:
    """Per topic with messages (on the channels ``select`` accepts, default all) its
    payloads in log-time order, ties in file order (channels of one topic merged), from the
    indexes; topics in the order of their first message.

    Raises :class:`Unsupported` when the file cannot be read exactly this way."""
    try:
        return _read_topics(Path(path), select)
    except (ValueError, IndexError, OverflowError, struct.error) as exc:  # a malformed file
        raise Unsupported(f"{path}: {exc}") from exc


def _read_topics(path: Path, select: Callable[[Channel], bool] | None) -> dict[str, TopicMessages]:
    mm = memmap(path)
    summary = read_summary(mm)
    if not summary.chunks:
        raise Unsupported("no chunk index")
    if summary.message_counts is None:
        raise Unsupported("no statistics record")
    topic_names: list[str] = []
    topic_of: dict[int, int] = {}
    for cid, channel in sorted(summary.channels.items()):
        if select is None or select(channel):
            if channel.topic not in topic_names:
                topic_names.append(channel.topic)
            topic_of[cid] = topic_names.index(channel.topic)
    chunks = _chunks(mm, summary, set(topic_of))
    # Every wanted channel's messages are all indexed (rosbags reads the chunks' records).
    for cid in topic_of:
        indexed = sum(c.within[cid].size for c in chunks if cid in c.within)
        if indexed != summary.message_counts.get(cid, 0):
            raise Unsupported(
                f"channel {cid}: the indexes hold {indexed} of "
                f"{summary.message_counts.get(cid, 0)} messages"
            )
    lookup = np.full(max(topic_of, default=0) + 1, -1, dtype=np.int64)
    for cid, number in topic_of.items():
        lookup[cid] = number
    parts: list[list[tuple[NDArray[np.uint8], NDArray[np.int64], NDArray[np.int64]]]] = [
        [] for _ in topic_names
    ]
    sizes: list[set[int]] = [set() for _ in topic_names]
    for buffer, located in _batches(mm, chunks):
        for number, data, log_time, key in _gather(buffer, located, lookup, topic_names):
            parts[number].append((data, log_time, key))
            sizes[number].add(data.shape[1])
    out: dict[str, TopicMessages] = {}
    first: dict[str, tuple[int, int]] = {}
    for number, topic in enumerate(topic_names):
        if not parts[number]:
            continue
        if len(sizes[number]) != 1:
            raise Unsupported(f"{topic}: messages of different sizes")
        data = np.concatenate([d for d, _, _ in parts[number]])
        topic_time = np.concatenate([t for _, t, _ in parts[number]])
        topic_key = np.concatenate([k for _, _, k in parts[number]])
        parts[number] = []
        if np.any(np.diff(topic_time) < 0) or np.any(np.diff(topic_key) <= 0):
            order = np.lexsort((topic_key, topic_time))
            data, topic_time, topic_key = data[order], topic_time[order], topic_key[order]
            if np.any((np.diff(topic_key) == 0) & (np.diff(topic_time) == 0)):
                raise Unsupported(f"{topic}: the index lists a message twice")
        out[topic] = TopicMessages(data, topic_time)
        first[topic] = (int(topic_time[0]), int(topic_key[0]))
    return {topic: out[topic] for topic in sorted(out, key=first.__getitem__)}


def _gather(
    buffer: NDArray[np.uint8], located: _Located, lookup: NDArray[np.int64], topics: list[str]
) -> Iterator[tuple[int, NDArray[np.uint8], NDArray[np.int64], NDArray[np.int64]]]:
    """Per topic with messages in this buffer: (topic number, payloads (messages x size), log
    times, ordering keys), after checking the Message records' headers."""
    pos = located.position
    head = _records(buffer, _HEADER)[pos]
    if np.any(head["length"] >= np.uint64(2**62)) or np.any(head["log_time"] >= np.uint64(2**63)):
        raise Unsupported("a message record length or log time out of range")
    length = head["length"].astype(np.int64)
    log_time = head["log_time"].astype(np.int64)
    chunk = located.chunk
    if (
        np.any(head["opcode"] != OP_MESSAGE)
        or np.any(head["channel"] != located.channel)
        or np.any(pos + 9 + length > located.records_end[chunk])
    ):
        raise Unsupported("the message indexes do not point at their messages")
    # rosbags reads a chunk's messages logged within the chunk's range only
    if np.any(log_time < located.start_time[chunk]) or np.any(log_time > located.end_time[chunk]):
        raise Unsupported("a message's log time lies outside its chunk's range")
    del head, chunk
    topic_key = lookup[located.channel]
    by_topic = np.argsort(topic_key, kind="stable")
    bounds = np.searchsorted(topic_key[by_topic], np.arange(len(topics) + 1))
    for number, topic in enumerate(topics):
        members = by_topic[bounds[number] : bounds[number + 1]]
        if members.size == 0:
            continue
        sizes = length[members]
        if sizes.min() != sizes.max():
            raise Unsupported(f"{topic}: messages of different sizes")
        size = int(sizes[0]) - MESSAGE_FIELDS
        if size < 0:
            raise Unsupported(f"{topic}: message record shorter than its header")
        at = pos[members]
        data = (
            _records(buffer, np.dtype((np.void, size)))[at + MESSAGE_HEADER]
            .view(np.uint8)
            .reshape(at.size, size)
            if size
            else np.zeros((at.size, 0), dtype=np.uint8)
        )
        yield number, data, log_time[members], located.key[members]
