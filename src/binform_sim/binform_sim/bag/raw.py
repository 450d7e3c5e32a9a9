"""A bag's raw messages per topic, from its MCAP indexes or with rosbags' reader, and what
every decoder of binform's fixed message layouts needs of them (ROS-free).

A bag is read from its MCAP indexes without a per-message Python loop
(:mod:`binform_sim.bag.mcap_index`); a bag that cannot be read exactly that way (compressed,
split, a topic of variable message size, ...) is read message by message with rosbags,
with the same result.
"""

from __future__ import annotations

from pathlib import Path, PurePath
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.metadata import parse_qos

from binform_common import topics
from binform_common.discretize import Array
from binform_sim.bag import mcap_index, recovery
from binform_sim.scenario import Scenario, parse_scenario

# A topic's messages: (messages x size) bytes when all have one size, else a list of bytes.
# Both support len(), indexing and slicing; .nbytes / sum(map(len, ...)) give the bytes.
Messages = NDArray[np.uint8] | list[bytes]


class BagError(RuntimeError):
    """The bag is missing, unreadable, or not a binform run."""


def read_raw(bag: Path, wanted: set[str] | None = None) -> dict[str, Messages]:
    """Raw messages per topic, in log order (ties in write order), topics in the order of
    their first message; every fixed-size topic as a (messages x size) uint8 array."""
    bag = Path(bag)
    problem = recovery.unclosed_problem(bag)
    if problem is not None:
        raise BagError(problem)
    try:
        return read_raw_indexed(bag, wanted)
    except mcap_index.Unsupported:
        return read_raw_rosbags(bag, wanted)


def read_raw_rosbags(bag: Path, wanted: set[str] | None = None) -> dict[str, Messages]:
    """:func:`read_raw` message by message with rosbags' reader (any bag rosbags reads)."""
    out: dict[str, list[bytes]] = {}
    with Reader(bag) as reader:
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for connection, _, data in reader.messages(connections=connections):
            out.setdefault(connection.topic, []).append(data)
    return {
        topic: block(msgs) if len({len(m) for m in msgs}) == 1 else msgs
        for topic, msgs in out.items()
    }


def block(messages: Messages) -> NDArray[np.uint8]:
    """Equal-sized messages as one (messages x size) array."""
    if isinstance(messages, np.ndarray):
        return messages
    if not messages:
        return np.zeros((0, 0), dtype=np.uint8)
    return np.frombuffer(b"".join(messages), dtype=np.uint8).reshape(len(messages), -1)


def read_raw_indexed(bag: Path, wanted: set[str] | None = None) -> dict[str, Messages]:
    """:func:`read_raw` from the MCAP indexes (:mod:`binform_sim.bag.mcap_index`); raises
    :class:`mcap_index.Unsupported` for a bag it cannot read exactly as rosbags reads it."""

    try:
        info: Any = yaml.load(
            (bag / "metadata.yaml").read_text(),
            Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader),
        )
        info = info["rosbag2_bagfile_information"]
        files = list(info["relative_file_paths"])
        mode = str(info.get("compression_mode", "") or "").lower()
        storage, version = info["storage_identifier"], int(info["version"])
        entries = [x["topic_metadata"] for x in info["topics_with_message_count"]]
        connections = [
            (
                x["name"],
                x["type"],
                x["serialization_format"],
                parse_qos(x.get("offered_qos_profiles", [])),
            )
            for x in entries
        ]
    except Exception as exc:  # rosbags' reader reports what is wrong with it
        raise mcap_index.Unsupported(f"metadata.yaml: {exc}") from exc
    if storage != "mcap" or len(files) != 1 or mode not in ("", "none") or version > 9:
        raise mcap_index.Unsupported(
            f"{storage} bag of {len(files)} files, compression {mode!r}, version {version}"
        )
    if any(fmt != "cdr" for _, _, fmt, _ in connections):
        raise mcap_index.Unsupported("a serialization format other than cdr")
    path = bag / PurePath(files[0]).name
    if not path.is_file():
        raise mcap_index.Unsupported(f"{path} is missing")
    chosen = [c for c in connections if wanted is None or c[0] in wanted]
    chosen = chosen or connections  # as rosbags: an empty selection selects every connection

    def select(channel: mcap_index.Channel) -> bool:
        """The channels rosbags' directory reader yields for the chosen connections."""
        schema = channel.schema or "__schemaless__"
        qos = channel.metadata.get("offered_qos_profiles")
        return any(
            channel.topic == topic
            and schema == msgtype
            and channel.message_encoding == fmt
            and (parse_qos(qos) if qos is not None else []) == offered
            for topic, msgtype, fmt, offered in chosen
        )

    return {topic: m.data for topic, m in mcap_index.read_topics(path, select).items()}


def read_run(bag: Path) -> tuple[dict[str, Messages], str]:
    """:func:`read_raw` of a binform run's bag in the run's own topic names, and the run's
    namespace: a run under ``--namespace team_a`` recorded /team_a/agent_1/odom, read as
    /agent_1/odom, namespace "/team_a" ("/" for the root; binform_common.topics)."""
    raw = read_raw(bag)
    namespace = topics.namespace_of(raw) or topics.ROOT
    return {topics.rooted(namespace, topic): m for topic, m in raw.items()}, namespace


def topic_stats(
    raw: dict[str, Messages], bag: Path, namespace: str = topics.ROOT
) -> dict[str, dict[str, Any]]:
    """Messages and serialized bytes per recorded topic (types from the bag's connections),
    in the names of ``raw`` (:func:`read_run`'s: the run's own in its ``namespace``)."""
    with Reader(bag) as reader:
        types = {topics.rooted(namespace, c.topic): c.msgtype for c in reader.connections}
    return {
        topic: {
            "type": types.get(topic, "?"),
            "messages": len(msgs),
            "bytes": int(getattr(msgs, "nbytes", None) or sum(map(len, msgs))),
        }
        for topic, msgs in sorted(raw.items())
    }


def scenario_of(raw: dict[str, Messages], bag: Path) -> Scenario:
    if len(raw.get(topics.SCENARIO, [])) == 0:
        raise BagError(f"{bag} has no {topics.SCENARIO} message: not a binform run")
    data = bytes(raw[topics.SCENARIO][0])
    (length,) = np.frombuffer(data[4:8], dtype="<u4")
    text = data[8 : 8 + int(length) - 1].decode()
    return parse_scenario(yaml.safe_load(text), f"{bag} ({topics.SCENARIO})")


def doubles(messages: Messages, offset: int, count: int) -> Array:
    """(len(messages), count) doubles at ``offset`` of equal-sized messages."""
    if len(messages) == 0:
        return np.zeros((0, count))
    rows = block(messages)
    return rows[:, offset : offset + 8 * count].copy().view("<f8")


def stamps_ns(messages: Messages) -> NDArray[np.int64]:
    rows = block(messages)
    sec = rows[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64)
    nanosec = rows[:, 8:12].copy().view("<u4")[:, 0].astype(np.int64)
    return sec * 1_000_000_000 + nanosec
