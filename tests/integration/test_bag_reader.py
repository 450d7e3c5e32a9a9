"""Reading a bag from its MCAP indexes (binform_sim.bag.mcap_index) gives exactly what rosbags'
reader gives, message by message; a bag it cannot read that way falls back to rosbags.

Real bags, written with rosbags' writer (MCAP, version 9) as the recorder writes them.
"""

from __future__ import annotations

import random
import shutil
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from binform_sim.bag import mcap_index
from binform_sim.bag.compression import set_chunk_compression
from binform_sim.bag.reader import read_raw, read_raw_indexed, read_raw_rosbags
from support import bag_messages

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
# topic -> (type, payload size); odd sizes make the payloads unaligned in the file.
TOPICS = {
    "/clock": ("rosgraph_msgs/msg/Clock", 12),
    "/agent_1/odom": ("nav_msgs/msg/Odometry", 708),
    "/agent_1/force": ("geometry_msgs/msg/WrenchStamped", 77),
    "/edge_1/sign": ("geometry_msgs/msg/Vector3Stamped", 61),
}


def write_bag(
    path: Path,
    steps: int,
    *,
    variable: str | None = None,
    late: bool = True,
    compression: str = "",
) -> Path:
    """Every topic once a step, in a shuffled order and with some messages logged late (out of
    log-time order, as the recorder logs what arrives at the message's own stamp), ties within
    a step; a latched-style single message at t = 0 written after the first steps."""
    rng = random.Random(7)
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    with writer:
        if compression:
            set_chunk_compression(writer, compression)
        conns = {
            t: writer.add_connection(t, msgtype, typestore=TYPESTORE)
            for t, (msgtype, _) in TOPICS.items()
        }
        scenario = writer.add_connection(
            "/binform/scenario", "std_msgs/msg/String", typestore=TYPESTORE
        )
        pending: list[tuple[str, int, bytes]] = []
        for step in range(steps):
            stamp = step * 1_000_000
            order = list(TOPICS)
            rng.shuffle(order)
            for topic in order:
                size = TOPICS[topic][1]
                if topic == variable:
                    size += step % 5
                payload = step.to_bytes(4, "little") + topic.encode()[:4]
                payload += bytes(rng.getrandbits(8) for _ in range(8))
                payload = (payload * (size // len(payload) + 1))[:size]
                if late and rng.random() < 0.1:
                    pending.append((topic, stamp, payload))
                else:
                    writer.write(conns[topic], stamp, payload)
            if step == 3:
                writer.write(scenario, 0, b"\x00\x01\x00\x00\x06\x00\x00\x00hello\x00")
            if pending and rng.random() < 0.3:
                for topic, at, payload in pending:
                    writer.write(conns[topic], at, payload)
                pending.clear()
        for topic, at, payload in pending:
            writer.write(conns[topic], at, payload)
    return path


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_bag(tmp_path_factory.mktemp("bags") / "fixed", 2500)


def test_the_bag_exercises_several_chunks_and_out_of_order_log_times(bag: Path) -> None:
    mm = np.memmap(bag / "fixed.mcap", dtype=np.uint8, mode="r")
    assert len(mcap_index.read_summary(mm).chunks) >= 3
    times = [t for msgs in bag_messages(bag).values() for t, _ in msgs]
    assert len(times) > len(set(times))  # ties across topics
    # written out of log-time order within a topic: the index order is not the read order
    summary = mcap_index.read_summary(mm)
    odom = next(c.id for c in summary.channels.values() if c.topic == "/agent_1/odom")
    chunk = next(c for c in summary.chunks if odom in c.message_index_offsets)
    at = chunk.message_index_offsets[odom]
    count = int(mm[at + 11 : at + 15].view("<u4")[0]) // 16
    logged = mm[at + 15 : at + 15 + 16 * count].view("<u8")[::2]
    assert np.any(np.diff(logged.astype(np.int64)) < 0)


def test_indexed_read_equals_rosbags_message_by_message(bag: Path) -> None:
    expected = bag_messages(bag)
    got = mcap_index.read_topics(bag / "fixed.mcap")
    assert list(got) == list(expected)  # topics in order of their first message
    for topic, msgs in expected.items():
        size = TOPICS.get(topic, ("", 14))[1]
        assert got[topic].data.shape == (len(msgs), size)
        assert got[topic].data.dtype == np.uint8
        assert got[topic].log_time.tolist() == [t for t, _ in msgs]
        assert [bytes(row) for row in got[topic].data] == [d for _, d in msgs]


def test_read_raw_takes_the_indexed_path_and_matches_rosbags(bag: Path) -> None:
    fast, slow = read_raw_indexed(bag), read_raw_rosbags(bag)
    assert list(fast) == list(slow) == list(read_raw(bag))
    for topic in slow:
        assert isinstance(fast[topic], np.ndarray)
        np.testing.assert_array_equal(fast[topic], slow[topic])
    wanted = {"/clock", "/edge_1/sign"}
    part = read_raw_indexed(bag, wanted)
    assert set(part) == wanted
    for topic in wanted:
        np.testing.assert_array_equal(part[topic], slow[topic])


def test_a_variable_size_topic_falls_back_to_rosbags(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "variable", 1500, variable="/agent_1/force")
    with pytest.raises(mcap_index.Unsupported, match="sizes"):
        read_raw_indexed(bag)
    raw = read_raw(bag)
    expected = bag_messages(bag)
    assert list(raw) == list(expected)
    assert isinstance(raw["/agent_1/force"], list)
    assert raw["/agent_1/force"] == [d for _, d in expected["/agent_1/force"]]
    for topic in set(expected) - {"/agent_1/force"}:
        assert raw[topic].tobytes() == b"".join(d for _, d in expected[topic])
    # a selection without the variable topic still reads from the indexes
    fast = read_raw_indexed(bag, {"/clock"})
    np.testing.assert_array_equal(fast["/clock"], raw["/clock"])


@pytest.mark.parametrize("compression", ["zstd", "lz4"])
def test_a_compressed_bag_reads_from_its_indexes_as_rosbags_reads_it(
    tmp_path: Path, compression: str
) -> None:
    bag = write_bag(tmp_path / compression, 2500, compression=compression)
    mcap = next(bag.glob("*.mcap"))
    chunks = mcap_index.read_summary(np.memmap(mcap, dtype=np.uint8, mode="r")).chunks
    assert len(chunks) >= 3 and {c.compression for c in chunks} == {compression}
    assert all(c.compressed_size < c.uncompressed_size for c in chunks)
    fast, slow = read_raw_indexed(bag), read_raw_rosbags(bag)
    assert list(fast) == list(slow)
    for topic in slow:
        np.testing.assert_array_equal(fast[topic], slow[topic])
    plain = read_raw_indexed(write_bag(tmp_path / "plain", 2500))
    assert list(plain) == list(fast)
    for topic in plain:
        np.testing.assert_array_equal(plain[topic], fast[topic])


def test_an_unknown_chunk_compression_falls_back_to_rosbags(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "zstd", 300, compression="zstd")
    mcap = next(bag.glob("*.mcap"))
    data = mcap.read_bytes().replace(b"\x04\x00\x00\x00zstd", b"\x04\x00\x00\x00brot")
    mcap.write_bytes(data)
    with pytest.raises(mcap_index.Unsupported, match="brot"):
        mcap_index.read_topics(mcap)


def test_a_file_without_its_summary_is_not_read_from_indexes(bag: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.mcap"
    shutil.copy(bag / "fixed.mcap", cut)
    with cut.open("r+b") as f:
        f.truncate(cut.stat().st_size - 100)
    with pytest.raises(mcap_index.Unsupported):
        mcap_index.read_topics(cut)


def test_two_connections_on_one_topic_merge_in_log_order(tmp_path: Path) -> None:
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    forever = QosTime(sec=0, nsec=0)
    qos = [
        Qos(
            QosHistory.KEEP_LAST,
            depth,
            QosReliability.RELIABLE,
            QosDurability.VOLATILE,
            forever,
            forever,
            QosLiveliness.AUTOMATIC,
            forever,
            False,
        )
        for depth in (1, 10)
    ]
    bag = tmp_path / "two"
    rng = random.Random(3)
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = [
            writer.add_connection(
                "/x", "std_msgs/msg/Float64", typestore=TYPESTORE, offered_qos_profiles=[q]
            )
            for q in qos
        ]
        for step in range(40_000):
            payload = bytes([step % 256, 0, 0, 0]) + step.to_bytes(8, "little")
            writer.write(conns[rng.randrange(2)], (step // 3) * 1000 + rng.randrange(2), payload)
    expected = bag_messages(bag)
    got = mcap_index.read_topics(bag / "two.mcap")
    assert got["/x"].log_time.tolist() == [t for t, _ in expected["/x"]]
    assert got["/x"].data.tobytes() == b"".join(d for _, d in expected["/x"])
    np.testing.assert_array_equal(read_raw_indexed(bag)["/x"], read_raw_rosbags(bag)["/x"])


def test_a_selection_without_any_recorded_topic_reads_as_rosbags_does(bag: Path) -> None:
    # rosbags' reader reads every connection for an empty selection; read_raw keeps that
    fast, slow = read_raw_indexed(bag, {"/nothing"}), read_raw_rosbags(bag, {"/nothing"})
    assert list(fast) == list(slow)


def test_orbit_matches_the_step_by_step_exosystem():
    from binform_common.discretize import expm
    from binform_sim.bag.reader import orbit

    ad = expm(np.kron(np.eye(2), np.array([[0.0, 1.0], [-1.0, 0.0]])) * 1e-3)
    w0 = np.array([0.1, 0.2, -0.3, 0.4])
    fast = orbit(ad, w0, 5001)
    slow = np.empty_like(fast)
    slow[0] = w0
    for k in range(1, fast.shape[0]):
        slow[k] = ad @ slow[k - 1]
    assert fast.shape == (5001, 4) and np.max(np.abs(fast - slow)) < 1e-12
    # a rotation keeps the norm of each (cos, sin) pair: 5 s of the exosystem
    assert np.allclose(np.linalg.norm(fast[:, :2], axis=1), np.linalg.norm(w0[:2]))
