"""``binform bag recover``: a bag whose recorder died before closing it, made whole again.

A recorder that is killed (SIGKILL, a crash) or cannot write (a full disk) leaves an MCAP
file without its summary and footer, and the bag without metadata.yaml: no indexed reader
opens it. Its records up to the last complete chunk are intact, though (rosbags' writer
writes a chunk, 1 MiB of records, at a time), and they are read in file order until the
first incomplete record (binform_sim.bag.mcap_salvage). Recovery copies those messages into
a new bag with rosbags' writer (chunk indexes, summary, metadata.yaml; through
binform_sim.bag.fast_write), swaps it in, and keeps the damaged directory beside it: like
``ros2 bag reindex``, but the MCAP file itself is repaired too.
"""

from __future__ import annotations

import contextlib
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from binform_common import topics
from binform_sim.bag.compression import COMPRESSORS, DEFAULT, set_chunk_compression
from binform_sim.bag.fast_write import message_writer
from binform_sim.bag.mcap_index import MAGIC
from binform_sim.bag.mcap_salvage import salvage

DAMAGED_SUFFIX = ".damaged"


class NothingToRecover(ValueError):
    """The directory holds no bag that needs recovery; the message says what it holds."""


@dataclass(frozen=True)
class Recovered:
    """What a recovery saved: message counts per topic, the last log time, where the
    damaged original is kept."""

    counts: dict[str, int]
    last_ns: int
    damaged: Path

    @property
    def messages(self) -> int:
        return sum(self.counts.values())

    def complete_steps(self, step_topics: list[str]) -> int:
        """Steps that every step topic holds (step 0 .. this - 1)."""
        return min((self.counts.get(t, 0) for t in step_topics), default=0)


def _closed(path: Path) -> bool:
    """An MCAP file that ends with its footer's magic (its writer closed it)."""
    with path.open("rb") as stream:
        size = stream.seek(0, 2)
        stream.seek(max(0, size - len(MAGIC)))
        return size > 2 * len(MAGIC) and stream.read() == MAGIC


def unclosed_files(bag: Path) -> list[Path]:
    """The MCAP files of a bag that was never closed (a recorder killed, a full disk): no or
    an empty metadata.yaml, or a file without its footer. Empty if the bag is closed."""
    files = sorted(bag.glob("*.mcap")) if bag.is_dir() else []
    metadata = bag / "metadata.yaml"
    if metadata.is_file() and metadata.stat().st_size > 0 and all(map(_closed, files)):
        return []
    return files


def unclosed_problem(bag: Path) -> str | None:
    """Why ``bag`` cannot be read as it is, and what to do (None: it is a closed bag): no
    metadata.yaml, an empty one, or an MCAP file that ends before its footer."""
    files = sorted(bag.glob("*.mcap")) if bag.is_dir() else []
    metadata = bag / "metadata.yaml"
    recover = f"`binform bag recover {bag}` rebuilds it from its complete chunks"
    if not metadata.is_file() and not files:
        return f"{bag} is not a rosbag2 directory (no metadata.yaml, no MCAP file)"
    if not metadata.is_file() or metadata.stat().st_size == 0:
        return (
            f"{bag} was never closed (its metadata.yaml is missing or empty: the recorder "
            f"was killed, or the disk filled); {recover}"
        )
    cut = [path.name for path in files if not _closed(path)]
    if cut:
        return (
            f"{bag}: {', '.join(cut)} ends before its footer (truncated, or its recorder "
            f"was killed), although metadata.yaml is there; {recover}"
        )
    return None


def _chunk_compression(path: Path) -> str:
    """The compression of the file's first chunk, as binform names it (zstd, lz4, none)."""
    with path.open("rb") as stream, contextlib.suppress(McapError, EOFError, ValueError):
        for record in StreamReader(stream, emit_chunks=True).records:
            if isinstance(record, Chunk):
                names = {mcap: name for name, (mcap, _) in COMPRESSORS.items()}
                return names.get(record.compression, DEFAULT)
    return DEFAULT


def _write(files: list[Path], target: Path) -> tuple[dict[str, int], int]:
    """The salvaged messages of ``files`` into a new bag at ``target``."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    writer = Writer(target, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    set_chunk_compression(writer, _chunk_compression(files[0]))
    writes: dict[tuple[str, str], Callable[[int, bytes], None]] = {}
    counts: dict[str, int] = {}
    last = 0
    try:
        for path in files:
            for topic, schema, log_time, data in salvage(path):
                key = (topic, schema or topics.STRING_TYPE)
                if key not in writes:
                    connection = writer.add_connection(*key, typestore=typestore)
                    writes[key] = message_writer(writer, connection)  # Writer.write's bytes
                writes[key](log_time, data)
                counts[topic] = counts.get(topic, 0) + 1
                last = max(last, log_time)
    finally:
        writer.close()
    return counts, last


def recover(bag: Path) -> Recovered:
    """Rebuild ``bag`` (a rosbag2 directory) from the complete records of its MCAP files.

    The new bag is written beside the old one and swapped in only when it is complete; the
    damaged directory is kept as ``<bag>.damaged``. On an I/O error (a full disk) the
    partial copy is removed and the damaged bag stays as it was."""
    files = unclosed_files(bag)
    if not files:
        if (bag / "metadata.yaml").is_file():
            raise NothingToRecover(f"{bag} was closed properly; nothing to recover")
        raise NothingToRecover(f"{bag} holds no MCAP file to recover")
    damaged = bag.with_name(bag.name + DAMAGED_SUFFIX)
    if damaged.exists():
        raise NothingToRecover(
            f"{damaged} exists from an earlier recovery; move it away and run again"
        )
    work = bag.parent / f".{bag.name}.recovering"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    try:
        counts, last = _write(files, work / bag.name)
        bag.rename(damaged)
        (work / bag.name).rename(bag)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return Recovered(counts, last, damaged)
