"""Compressed bags through a real run: every reader reads every message, equal to an
uncompressed run of the same scenario (lockstep runs are deterministic)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from binform_sim.bag import compression, mcap_index
from binform_sim.bag.reader import read_raw, read_raw_rosbags
from binform_sim.cli import COMPRESSIONS
from support import RecordedRun, bag_messages, binform, record_run

pytestmark = [pytest.mark.integration, pytest.mark.xdist_group("paper_run_d")]


@pytest.fixture(scope="module")
def runs(paper_run_d: RecordedRun, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The bag directory of a 0.5 s run of paper run D per compression: the shared run
    (zstd, one process per node) and the same scenario in one container with each other."""
    tmp = tmp_path_factory.mktemp("compression")
    bags = {"zstd": paper_run_d.out / "bag"}
    for kind in set(COMPRESSIONS) - {"zstd"}:
        out = tmp / kind
        options = ("--compression", kind, "--placement", "single", "--no-analysis")
        record_run(paper_run_d.scenario_file, out, *options)
        bags[kind] = out / "bag"
    return bags


def mcap_messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Every (log time, bytes) per topic with the mcap package, each message also decoded."""
    (path,) = bag.glob("*.mcap")
    out: dict[str, list[tuple[int, bytes]]] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            assert decoded is not None
            out.setdefault(channel.topic, []).append((message.log_time, message.data))
    return {topic: sorted(msgs, key=lambda m: m[0]) for topic, msgs in out.items()}


def test_the_cli_offers_every_compression_the_recorder_writes() -> None:
    assert set(COMPRESSIONS) == set(compression.COMPRESSIONS) == set(compression.COMPRESSORS)


@pytest.mark.parametrize("kind", ["zstd", "lz4"])
def test_compressed_bags_hold_what_an_uncompressed_run_holds(
    runs: dict[str, Path], kind: str
) -> None:
    bag, plain = runs[kind], runs["none"]
    (path,) = bag.glob("*.mcap")
    chunks = mcap_index.read_summary(mcap_index.memmap(path)).chunks
    assert chunks and {c.compression for c in chunks} == {kind}
    (plain_path,) = plain.glob("*.mcap")
    assert path.stat().st_size * 3 < plain_path.stat().st_size  # well compressed
    expected = bag_messages(plain)
    assert {len(m) for t, m in expected.items() if t != "/binform/scenario"} == {501}
    assert bag_messages(bag) == expected  # rosbags
    by_mcap = mcap_messages(bag)
    assert by_mcap == {t: sorted(m, key=lambda x: x[0]) for t, m in expected.items()}
    fast, same_bag, plain_run = read_raw(bag), read_raw_rosbags(bag), read_raw_rosbags(plain)
    assert list(fast) == list(same_bag)  # topic order: of first message, in this file
    assert set(fast) == set(plain_run)  # (the order of ties at t = 0 differs between runs)
    for topic in plain_run:
        assert isinstance(fast[topic], np.ndarray)  # read from the indexes, not message-wise
        np.testing.assert_array_equal(fast[topic], plain_run[topic])


def test_bag_info_shows_compression_and_ratio(runs: dict[str, Path]) -> None:
    zstd = binform("bag", "info", str(runs["zstd"])).stdout
    match = re.search(r"^Compression: +zstd chunks, ([\d.]+)x \(", zstd, re.M)
    assert match and float(match.group(1)) > 3, zstd
    assert re.search(
        r"^Compression: +none$", binform("bag", "info", str(runs["none"])).stdout, re.M
    )
