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
