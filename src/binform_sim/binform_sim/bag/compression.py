"""MCAP chunk compression of the bags binform writes: zstd (default), lz4 or none.

rosbags' MCAP writer compresses chunks (1 MiB of records each) with zstd when asked for
storage compression, and always writes ``compression_mode: ''`` in metadata.yaml, as ros2
bag does for MCAP chunk compression: readers learn it from each chunk. rosbags has no lz4
chunk writer and no level setting, so :func:`set_chunk_compression` sets the compressor of
the writer's MCAP storage itself (rosbags 0.11: ``McapWriter.compression``/``.compressor``,
both used only when a chunk is closed). Every reader of MCAP reads these chunks: rosbags,
mcap, Foxglove, ros2 bag and :mod:`binform_sim.bag.mcap_index`.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

import lz4.frame
from backports import zstd
from rosbags.rosbag2 import Writer

COMPRESSIONS = ("zstd", "lz4", "none")
DEFAULT = "zstd"
ZSTD_LEVEL = 3  # zstd's default; see docs/performance.md (bag size, recorder CPU)

COMPRESSORS: dict[str, tuple[str, Callable[[bytes], bytes]]] = {
    "zstd": ("zstd", partial(zstd.compress, level=ZSTD_LEVEL)),
    "lz4": ("lz4", lz4.frame.compress),
    "none": ("", lambda data: data),
}


def set_chunk_compression(writer: Writer, compression: str) -> None:
    """Compress the chunks of ``writer`` (opened, MCAP storage) with ``compression``."""
    if compression not in COMPRESSORS:
        raise ValueError(f"compression {compression!r}: use one of {', '.join(COMPRESSIONS)}")
    storage: Any = writer.storage  # rosbags' McapWriter; the attributes below are not typed
    if storage is None or not hasattr(storage, "compressor"):
        raise ValueError("chunk compression needs an opened writer with MCAP storage")
    storage.compression, storage.compressor = COMPRESSORS[compression]
