"""A recorded run back into a :class:`Trajectory`, from the bag alone.

The latched /binform/scenario says what ran. The raw messages come from
:mod:`binform_sim.bag.raw` (MCAP indexes, or rosbags), a lockstep bag is decoded by
:mod:`binform_sim.bag.decoding`, a realtime one resampled onto one time base by
:mod:`binform_sim.bag.realtime_decoding`; this module is what callers import.
"""

from __future__ import annotations

from pathlib import Path

from binform_common.exosystem import orbit
from binform_sim.bag.decoding import lockstep_trajectory
from binform_sim.bag.raw import (
    BagError,
    Messages,
    read_raw,
    read_raw_indexed,
    read_raw_rosbags,
    read_run,
    scenario_of,
    topic_stats,
)
from binform_sim.bag.realtime_decoding import is_realtime, realtime_diagnostics, realtime_trajectory
from binform_sim.scenario import Scenario
from binform_sim.trajectory import Trajectory

__all__ = [
    "BagError",
    "Messages",
    "is_realtime",
    "orbit",
    "read_raw",
    "read_raw_indexed",
    "read_raw_rosbags",
    "read_run",
    "read_trajectory",
    "realtime_diagnostics",
    "scenario_of",
    "topic_stats",
    "trajectory_from_raw",
]


def read_trajectory(bag: Path) -> tuple[Scenario, Trajectory]:
    """Scenario and every sample of every signal of a recorded run."""
    bag = Path(bag)
    return trajectory_from_raw(read_run(bag)[0], bag)


def trajectory_from_raw(raw: dict[str, Messages], bag: Path) -> tuple[Scenario, Trajectory]:
    """:func:`read_trajectory` from messages already read with :func:`read_run` (``bag``
    only names the source in errors)."""
    s = scenario_of(raw, bag)
    if is_realtime(raw):
        return realtime_trajectory(raw, bag, s)
    return lockstep_trajectory(raw, bag, s)
