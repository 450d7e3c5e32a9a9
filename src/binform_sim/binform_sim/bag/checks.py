"""The checks a run makes of its own bag once the recorder closed it: the messages per topic,
and the topics that hold fewer than every step."""

from __future__ import annotations

from pathlib import Path

from rosbags.rosbag2 import Reader

from binform_common import topics


def topic_counts(bag: Path) -> dict[str, int]:
    """Messages per topic of a closed bag, from its metadata."""
    with Reader(bag) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


def incomplete_topics(bag: Path, steps: int) -> dict[str, int]:
    """Topics of a finished run's bag that hold fewer than ``steps`` messages (the scenario:
    fewer than one)."""
    return {
        topic: count
        for topic, count in topic_counts(bag).items()
        if count < (1 if topic.endswith(topics.SCENARIO) else steps)  # also /team_a/binform/...
    }
