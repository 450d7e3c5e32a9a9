"""The recorder's per-message write (binform_sim.bag.fast_write) writes the bag that
rosbags' own Writer.write writes, byte for byte, over several chunks, compressed or not; its
batch write writes what those writes write, message by message in the same order."""

from __future__ import annotations

from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from binform_sim.bag.compression import set_chunk_compression
from binform_sim.bag.fast_write import batch_writer, message_writer

TOPICS = [
    ("/clock", "rosgraph_msgs/msg/Clock"),
    ("/edge_1/sign", "geometry_msgs/msg/Vector3Stamped"),
]
TOPICS += [(f"/agent_{i}/odom", "nav_msgs/msg/Odometry") for i in range(1, 40)]


def write_bag(path: Path, compression: str, fast: bool) -> Path:
    """A bag of 3 MB in 2,000 steps (several 1 MiB chunks), stamps out of order now and then."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    set_chunk_compression(writer, compression)
    connections = [writer.add_connection(t, m, typestore=typestore) for t, m in TOPICS]
    writers = [message_writer(writer, c) for c in connections]
    for step in range(2000):
        stamp = step * 1_000_000 - (500_000 if step % 97 == 5 else 0)
        for k, connection in enumerate(connections):
            data = bytes([k % 256]) * (12 + 4 * (k % 5)) + step.to_bytes(4, "little")
            if fast:
                writers[k](stamp, data)
            else:
                writer.write(connection, stamp, data)
    writer.close()
    return path


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_the_fast_write_is_rosbags_write_byte_for_byte(tmp_path, compression):
    (tmp_path / "fast").mkdir(), (tmp_path / "rosbags").mkdir()
    ours = write_bag(tmp_path / "fast" / "bag", compression, fast=True)
    theirs = write_bag(tmp_path / "rosbags" / "bag", compression, fast=False)
    assert (ours / "bag.mcap").read_bytes() == (theirs / "bag.mcap").read_bytes()
    assert (ours / "metadata.yaml").read_text() == (theirs / "metadata.yaml").read_text()
    with Reader(ours) as reader:
        assert reader.message_count == 2000 * len(TOPICS)
        assert len({c.topic for c in reader.connections}) == len(TOPICS)
        assert reader.duration > 0


def write_in_batches(path: Path, batched: bool, block: int = 7) -> Path:
    """3,000 steps written a block of steps at a time, topic after topic: each topic's
    block in one batch write, or each message with rosbags' Writer.write."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    set_chunk_compression(writer, "zstd")
    connections = [writer.add_connection(t, m, typestore=typestore) for t, m in TOPICS]
    batches = [batch_writer(writer, c) for c in connections]
    for start in range(0, 3000, block):
        steps = range(start, min(start + block, 3000))
        for k, connection in enumerate(connections):
            stamps = [step * 1_000_000 - (500_000 if step % 97 == 5 else 0) for step in steps]
            datas = [bytes([k % 256]) * (12 + 4 * (k % 5)) + s.to_bytes(4, "little") for s in steps]
            if batched:
                batches[k](stamps, datas)
            else:
                for stamp, data in zip(stamps, datas):
                    writer.write(connection, stamp, data)
    writer.close()
    return path


def test_the_batch_write_is_rosbags_write_byte_for_byte(tmp_path):
    (tmp_path / "batch").mkdir(), (tmp_path / "rosbags").mkdir()
    ours = write_in_batches(tmp_path / "batch" / "bag", batched=True)
    theirs = write_in_batches(tmp_path / "rosbags" / "bag", batched=False)
    assert (ours / "bag.mcap").read_bytes() == (theirs / "bag.mcap").read_bytes()
    assert (ours / "metadata.yaml").read_text() == (theirs / "metadata.yaml").read_text()
    with Reader(ours) as reader:  # several chunks: a batch closes one in its middle
        assert reader.message_count == 3000 * len(TOPICS)


def test_a_foreign_connection_is_refused(tmp_path):
    typestore = get_typestore(Stores.ROS2_JAZZY)
    one, two = (Writer(tmp_path / n, version=9, storage_plugin=StoragePlugin.MCAP) for n in "ab")
    one.open(), two.open()
    connection = two.add_connection("/clock", "rosgraph_msgs/msg/Clock", typestore=typestore)
    for made in (message_writer, batch_writer):
        with pytest.raises(ValueError, match="/clock: not a connection of this writer"):
            made(one, connection)
    one.close(), two.close()
