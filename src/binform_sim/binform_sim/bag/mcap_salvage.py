"""Every message of an MCAP file that was never closed, up to its first incomplete record.

A killed recorder leaves its file without summary and footer, the last record torn. Read
in file order (https://mcap.dev/spec), each complete chunk is decompressed at once and its
records unpacked with one ``struct`` call per message: what mcap's stream reader yields,
several times faster (the most of a recovery's time; binform_sim.bag.recovery).
"""

from __future__ import annotations

import mmap
import struct
from collections.abc import Iterator
from pathlib import Path

from binform_sim.bag.mcap_index import DECOMPRESS
from binform_sim.bag.mcap_summary import (
    MAGIC,
    OP_CHANNEL,
    OP_CHUNK,
    OP_MESSAGE,
    OP_SCHEMA,
    Cursor,
)

_RECORD = struct.Struct("<BQ")  # opcode, length
_MESSAGE = struct.Struct("<HIQQ")  # channel, sequence, log time, publish time
_CHUNK = struct.Struct("<QQQI")  # start, end, uncompressed size, CRC

Salvaged = tuple[str, str | None, int, bytes]  # topic, schema name, log time, data


class _Names:
    """The schemas' names and the channels' (topic, schema name) seen so far."""

    def __init__(self) -> None:
        self.schemas: dict[int, str] = {}
        self.channels: dict[int, tuple[str, str | None]] = {}

    def take(self, op: int, body: bytes) -> None:
        cursor = Cursor(body)
        if op == OP_SCHEMA:
            sid = cursor.u16()
            self.schemas[sid] = cursor.string()
        elif op == OP_CHANNEL:
            cid, sid = cursor.u16(), cursor.u16()
            self.channels[cid] = (cursor.string(), self.schemas.get(sid))


def _records(data: bytes | mmap.mmap, start: int, end: int) -> Iterator[tuple[int, int, int]]:
    """(opcode, body start, body end) of each complete record in ``data[start:end]``."""
    pos = start
    while pos + _RECORD.size <= end:
        op, length = _RECORD.unpack_from(data, pos)
        body = pos + _RECORD.size
        if body + length > end:
            return  # torn: the writer was killed here
        yield op, body, body + length
        pos = body + length


def _chunk_records(data: mmap.mmap, start: int, end: int) -> bytes:
    """A chunk record's records, decompressed; ValueError if they do not decompress."""
    cursor = Cursor(data[start:end])
    _, _, size, _ = _CHUNK.unpack(cursor.take(_CHUNK.size))
    compression = cursor.string()
    stored = cursor.take(cursor.u64())
    records = DECOMPRESS[compression](stored) if compression else stored
    if len(records) != size:
        raise ValueError("a chunk that does not decompress to its size")
    return records


def _messages(records: bytes, names: _Names) -> Iterator[Salvaged]:
    unpack = _MESSAGE.unpack_from
    for op, start, end in _records(records, 0, len(records)):
        if op == OP_MESSAGE:
            cid, _, log_time, _ = unpack(records, start)
            if cid in names.channels:
                topic, schema = names.channels[cid]
                yield topic, schema, log_time, records[start + _MESSAGE.size : end]
        else:
            names.take(op, records[start:end])


def salvage(path: Path) -> Iterator[Salvaged]:
    """(topic, schema name, log time, data) of every message of the MCAP file at ``path`` in
    file order, up to its first incomplete record or chunk that cannot be read."""
    names = _Names()
    with path.open("rb") as stream:
        if stream.seek(0, 2) <= len(MAGIC):
            return
        with mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as data:
            if data[: len(MAGIC)] != MAGIC:
                return
            for op, start, end in _records(data, len(MAGIC), len(data)):
                if op == OP_CHUNK:
                    try:
                        records = _chunk_records(data, start, end)
                    except Exception:  # each library raises its own error: the end of it
                        return
                    yield from _messages(records, names)
                elif op in (OP_SCHEMA, OP_CHANNEL):
                    names.take(op, data[start:end])
