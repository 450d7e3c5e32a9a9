"""A real recorded bag (``binform run``, real nodes, rosbags' writer in the recorder) is read
from its MCAP indexes, and gives exactly what rosbags' message-by-message reader gives."""

from __future__ import annotations

import numpy as np
import pytest

from binform_sim.bag import mcap_index
from binform_sim.bag.reader import (
    read_raw,
    read_raw_indexed,
    read_raw_rosbags,
    read_trajectory,
    trajectory_from_raw,
)
from support import RecordedRun

pytestmark = [pytest.mark.integration, pytest.mark.xdist_group("paper_run_d")]


def test_a_recorded_bag_reads_from_its_indexes_as_rosbags_reads_it(paper_run_d: RecordedRun):
    bag = paper_run_d.out / "bag"
    slow = read_raw_rosbags(bag)
    fast = read_raw_indexed(bag)  # raises mcap_index.Unsupported if it cannot
    assert list(fast) == list(slow) == list(read_raw(bag))
    for topic, messages in slow.items():
        assert isinstance(messages, np.ndarray), topic  # every topic has one message size
        np.testing.assert_array_equal(fast[topic], messages)
    mcap = next(bag.glob("*.mcap"))
    assert mcap_index.read_topics(mcap)["/clock"].log_time.size == len(slow["/clock"])

    scenario, traj = read_trajectory(bag)
    _, expected = trajectory_from_raw(slow, bag)
    assert traj.t.shape[0] > 1
    for name, value in vars(expected).items():
        np.testing.assert_array_equal(getattr(traj, name), value, err_msg=name)


def test_a_truncated_bag_is_named_as_truncated(paper_run_d: RecordedRun, tmp_path) -> None:
    """A bag whose MCAP file lost its end (copied in part, its recorder killed after an
    earlier close) while metadata.yaml is there: every reader says so, and how to rebuild
    it, not "no metadata.yaml"."""
    import shutil

    from binform_sim.bag.info import NotABag, resolve_bag
    from binform_sim.bag.reader import BagError

    bag = tmp_path / "bag"
    shutil.copytree(paper_run_d.out / "bag", bag)
    mcap = next(bag.glob("*.mcap"))
    with mcap.open("r+b") as stream:
        stream.truncate(stream.seek(0, 2) * 9 // 10)
    said = [f"{bag}: {mcap.name} ends before its footer", "although metadata.yaml is there"]
    said.append(f"`binform bag recover {bag}` rebuilds it")
    for read, error in ((read_raw, BagError), (resolve_bag, NotABag)):
        with pytest.raises(error) as caught:
            read(bag)
        assert all(words in str(caught.value) for words in said), caught.value
        assert "no metadata.yaml" not in str(caught.value)
