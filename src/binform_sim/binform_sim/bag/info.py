"""``binform bag info``: ros2 bag info's summary of a bag, from its metadata (no ROS needed)."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import yaml

from binform_common.exit_codes import EXIT_INVALID, EXIT_OK
from binform_sim.bag import mcap_index
from binform_sim.bag.locate import NotABag, open_reader, resolve_bag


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


def cmd_bag_info(args: argparse.Namespace) -> int:
    try:
        print(info_text(resolve_bag(args.bag)))
    except NotABag as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    return EXIT_OK
