"""``binform bag info``: ros2 bag info's summary of a bag, from its metadata (no ROS needed);
and the checks a run makes of its own bag."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import yaml
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError

from binform_common import topics
from binform_common.exit_codes import EXIT_FAILED, EXIT_INVALID, EXIT_OK
from binform_common.files import cannot_write
from binform_sim.bag import mcap_index, recovery


class NotABag(ValueError):
    """The path holds no readable rosbag2 bag; the message says what to pass instead."""


def resolve_bag(path: str | Path) -> Path:
    """The rosbag2 directory of PATH: PATH itself (it holds metadata.yaml) or PATH/bag (a run
    directory); NotABag otherwise, naming `binform bag recover` for a bag never closed."""
    path = Path(path)
    for candidate in (path, path / "bag"):
        if recovery.unclosed_files(candidate):
            raise NotABag(recovery.unclosed_problem(candidate))
        if (candidate / "metadata.yaml").is_file():
            return candidate
    if not path.exists():
        raise NotABag(
            f"{path} does not exist; pass a run directory (binform run --out DIR) "
            f"or its bag directory DIR/bag"
        )
    raise NotABag(
        f"{path} is neither a rosbag2 directory (no metadata.yaml) nor a run "
        f"directory (no bag/metadata.yaml)"
    )


def open_reader(bag: Path) -> Any:
    """An opened rosbags Reader, or NotABag naming why the bag cannot be read."""
    try:
        reader = Reader(bag)
        reader.open()
    except (ReaderError, OSError) as exc:
        raise NotABag(f"cannot read the bag {bag}: {exc}") from None
    return reader


def _stamp(ns: int) -> str:
    """'Jan  1 1970 00:00:01.000000000 (1.000000000)' in local time, as ros2 bag info."""
    sec, frac = divmod(ns, 1_000_000_000)
    text = time.strftime("%b %e %Y %H:%M:%S", time.localtime(sec))
    return f"{text}.{frac:09d} ({sec}.{frac:09d})"


def _size(nbytes: int) -> str:
    if nbytes < 1024:
        return f"{nbytes} B"
    size = float(nbytes)
    for unit in ("KiB", "MiB", "GiB"):
        size /= 1024
        if size < 1024 or unit == "GiB":
            break
    return f"{size:.1f} {unit}"


def info_text(bag: Path) -> str:
    """``ros2 bag info``'s summary of a bag, from its metadata."""
    reader = open_reader(bag)
    try:
        files = [f["path"] for f in getattr(reader.storage, "files", [])] or sorted(
            p.name for p in bag.iterdir() if p.name != "metadata.yaml"
        )
        size = sum(p.stat().st_size for p in bag.iterdir() if p.is_file())
        count = reader.message_count
        # rosbags reports end = last + 1 ns and duration = last - first + 1 ns
        start = reader.start_time if count else 0
        end = reader.end_time - 1 if count else 0
        storage_id = _storage_id(bag)
        rows = [
            f"Topic: {c.topic} | Type: {c.msgtype} | Count: {c.msgcount} | "
            f"Serialization Format: {c.ext.serialization_format}"
            for c in reader.connections
        ]
        distro = reader.ros_distro or "unknown"
    finally:
        reader.close()
    pad = " " * len("Topic information: ")
    lines = [
        f"Files:             {', '.join(files)}",
        f"Bag size:          {_size(size)}",
        f"Storage id:        {storage_id}",
        f"Compression:       {compression_text(bag)}",
        f"ROS Distro:        {distro}",
        f"Duration:          {(end - start) / 1e9:.9f}s",
        f"Start:             {_stamp(start)}",
        f"End:               {_stamp(end)}",
        f"Messages:          {count}",
        "Topic information: " + f"\n{pad}".join(rows) if rows else "Topic information:",
    ]
    return "\n".join([f"Path:              {bag}", *lines])


def compression_text(bag: Path) -> str:
    """How the bag's MCAP chunks are compressed and by how much, from the chunk indexes."""
    chunks = []
    for path in sorted(bag.glob("*.mcap")):
        try:
            chunks += mcap_index.read_summary(mcap_index.memmap(path)).chunks
        except mcap_index.Unsupported as exc:
            return f"unknown ({path.name}: {exc})"
    kinds = sorted({c.compression or "none" for c in chunks})
    stored = sum(c.compressed_size for c in chunks)
    records = sum(c.uncompressed_size for c in chunks)
    if not chunks or kinds == ["none"]:
        return "none"
    return (
        f"{', '.join(kinds)} chunks, {records / max(stored, 1):.1f}x "
        f"({_size(stored)} for {_size(records)} of records)"
    )


def _storage_id(bag: Path) -> str:
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    return str(meta.get("rosbag2_bagfile_information", {}).get("storage_identifier", "?"))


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


def cmd_bag_info(args: argparse.Namespace) -> int:
    try:
        print(info_text(resolve_bag(args.bag)))
    except NotABag as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    return EXIT_OK


def unclosed_bag(path: str | Path) -> Path:
    """The rosbag2 directory of PATH (itself or PATH/bag) that was never closed."""
    path = Path(path)
    for candidate in (path, path / "bag"):
        if recovery.unclosed_files(candidate):
            return candidate
    resolve_bag(path)  # raises NotABag naming what PATH is
    raise recovery.NothingToRecover(f"{path}: the bag was closed properly; nothing to recover")


def recovered_text(result: recovery.Recovered) -> str:
    counts = result.counts
    return (
        f"recovered {result.messages} messages on {len(counts)} topics, up to "
        f"t = {result.last_ns / 1e9:.3f} s; the damaged original is kept in {result.damaged}"
    )


def cmd_bag_recover(args: argparse.Namespace) -> int:
    try:
        bag = unclosed_bag(args.bag)
        print(recovered_text(recovery.recover(bag)))
    except (NotABag, recovery.NothingToRecover) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except OSError as exc:  # a full disk: the partial copy removed, the bag as it was
        then = f"run `binform bag recover {args.bag}` again (nothing was changed)"
        print(cannot_write(exc, args.bag, then), file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
