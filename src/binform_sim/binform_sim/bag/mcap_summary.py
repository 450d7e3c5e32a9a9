"""The summary section of an MCAP file (https://mcap.dev/spec): its channels, the index of
every chunk, the message counts; read from a memory map of the file, record by record.
:mod:`.mcap_index` reads the messages with it."""

from __future__ import annotations

import mmap
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

MAGIC = b"\x89MCAP0\r\n"
FOOTER_SIZE = 1 + 8 + 20 + len(MAGIC)  # opcode, record length, summary_start/offset/crc
OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 0x02, 0x03, 0x04, 0x05, 0x06
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_STATISTICS = 0x07, 0x08, 0x0B
U16, U32, U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")


class Unsupported(Exception):
    """The file is not one this module reads exactly; read it another way."""


@dataclass(frozen=True)
class Channel:
    id: int
    topic: str
    schema: str  # the schema's name (the message type), "" if schemaless
    message_encoding: str
    metadata: dict[str, str]


class Cursor:
    """Little-endian MCAP primitives over a bytes object."""

    def __init__(self, data: bytes, pos: int = 0, end: int | None = None) -> None:
        self.data, self.pos = data, pos
        self.end = len(data) if end is None else end

    def take(self, size: int) -> bytes:
        if self.pos + size > self.end:
            raise Unsupported(f"truncated record at {self.pos}")
        out = self.data[self.pos : self.pos + size]
        self.pos += size
        return out

    def u16(self) -> int:
        value: int = U16.unpack(self.take(2))[0]
        return value

    def u32(self) -> int:
        value: int = U32.unpack(self.take(4))[0]
        return value

    def u64(self) -> int:
        value: int = U64.unpack(self.take(8))[0]
        return value

    def string(self) -> str:
        return self.take(self.u32()).decode()

    def string_map(self) -> dict[str, str]:
        sub = Cursor(self.take(self.u32()))
        out = {}
        while sub.pos < sub.end:
            key = sub.string()
            out[key] = sub.string()
        return out


@dataclass(frozen=True)
class ChunkIndex:
    start_time: int
    end_time: int
    offset: int
    length: int
    message_index_offsets: dict[int, int]
    message_index_length: int
    compression: str
    compressed_size: int
    uncompressed_size: int


@dataclass
class Summary:
    channels: dict[int, Channel]
    chunks: list[ChunkIndex]
    message_counts: dict[int, int] | None  # per channel, from the Statistics record


def memmap(path: Path) -> NDArray[np.uint8]:
    """The file as a read-only uint8 array over a memory map (no copy)."""
    with path.open("rb") as f:
        if path.stat().st_size < len(MAGIC) + FOOTER_SIZE:
            raise Unsupported(f"{path} is too short for an MCAP file")
        return np.frombuffer(mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ), dtype=np.uint8)


def read_summary(mm: NDArray[np.uint8]) -> Summary:
    """Channels, chunk indexes and statistics from the summary section."""
    size = mm.shape[0]
    if bytes(mm[:8]) != MAGIC or bytes(mm[-8:]) != MAGIC:
        raise Unsupported("not an MCAP file (magic)")
    footer_start = size - FOOTER_SIZE
    footer = Cursor(bytes(mm[footer_start : size - 8]))
    if footer.take(1)[0] != OP_FOOTER or footer.u64() != 20:
        raise Unsupported("no MCAP footer")
    summary_start = footer.u64()
    if summary_start == 0 or not len(MAGIC) < summary_start <= footer_start:
        raise Unsupported("no summary section (an unfinished recording?)")
    data = bytes(mm[summary_start:footer_start])
    cur = Cursor(data)
    schemas: dict[int, str] = {}
    channel_records: list[tuple[int, int, str, str, dict[str, str]]] = []
    chunks: list[ChunkIndex] = []
    counts: dict[int, int] | None = None
    while cur.pos < cur.end:
        op = cur.take(1)[0]
        length = cur.u64()
        rec = Cursor(data, cur.pos, cur.pos + length)
        cur.take(length)
        if op == OP_SCHEMA:
            key = rec.u16()
            schemas[key] = rec.string()
        elif op == OP_CHANNEL:
            key, schema_id = rec.u16(), rec.u16()
            topic, encoding = rec.string(), rec.string()
            channel_records.append((key, schema_id, topic, encoding, rec.string_map()))
        elif op == OP_CHUNK_INDEX:
            start, end, offset, chunk_length = (rec.u64() for _ in range(4))
            offsets_raw = rec.take(rec.u32())
            offsets = dict(struct.iter_unpack("<HQ", offsets_raw))
            index_length = rec.u64()
            compression = rec.string()
            compressed, uncompressed = rec.u64(), rec.u64()
            chunks.append(
                ChunkIndex(
                    start,
                    end,
                    offset,
                    chunk_length,
                    offsets,
                    index_length,
                    compression,
                    compressed,
                    uncompressed,
                )
            )
        elif op == OP_STATISTICS:
            rec.take(8 + 2 + 4 * 4 + 8 + 8)
            raw = rec.take(rec.u32())
            counts = dict(struct.iter_unpack("<HQ", raw))
    channels = {
        key: Channel(key, topic, schemas.get(schema_id, ""), encoding, meta)
        for key, schema_id, topic, encoding, meta in channel_records
    }
    chunks.sort(key=lambda c: c.offset)
    return Summary(channels, chunks, counts)
