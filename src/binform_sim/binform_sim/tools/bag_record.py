"""``binform bag record``: topics of any live system into an MCAP bag, like ``ros2 bag record``.

Every topic (``-a``), the topics named, or those a regular expression matches (``-e``),
subscribed once a publisher of it is discovered (looked for every 0.5 s, so topics that
appear later are recorded too), with the publishers' reliability and durability. The CDR
bytes go into the bag untouched, stamped with their receive time (ns, the system clock: what
``ros2 bag record`` does without ``--use-sim-time``). The bag is the one ``binform run``
writes (rosbags' MCAP writer, zstd chunks by default), so every reader of those reads it and
``binform bag recover`` rebuilds it after a crash. It stops on Ctrl-C or after
``--duration`` s and closes the bag either way.
"""

from __future__ import annotations

import argparse
import re
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, TypesysError, get_typestore

from binform_common.exit_codes import EXIT_FAILED, EXIT_OK
from binform_common.files import cannot_write
from binform_common.ros.message_types import message_class
from binform_sim.bag.compression import set_chunk_compression
from binform_sim.bag.fast_write import message_writer
from binform_sim.tools.echo import adapted_qos
from binform_sim.tools.session import UsageError, guarded, hidden, ros_session

DISCOVERY_PERIOD_S = 0.5
Writes = Callable[[int, bytes], None]


class TopicRecorder:
    """Subscribes to each wanted topic once it is discovered, and writes what comes."""

    def __init__(self, node: Node, writer: Writer, wanted: re.Pattern[str] | set[str]) -> None:
        self.node, self.writer, self.wanted = node, writer, wanted
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.counts: dict[str, int] = {}
        self.skipped: dict[str, str] = {}  # topic -> why it is not recorded

    def _wants(self, topic: str) -> bool:
        if isinstance(self.wanted, set):
            return topic in self.wanted
        return self.wanted.search(topic) is not None

    def discover(self) -> None:
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.counts or topic in self.skipped:
                continue
            if not self._wants(topic) or (isinstance(self.wanted, re.Pattern) and hidden(topic)):
                continue
            publishers = self.node.get_publishers_info_by_topic(topic)
            if not publishers:  # only subscribers so far: its QoS is the publishers' to say
                continue
            try:
                connection = self.writer.add_connection(topic, types[0], typestore=self.typestore)
                msg_type = message_class(types[0])
            except (TypesysError, ValueError) as exc:  # a type rosbags or this Python lacks
                self.skipped[topic] = f"{types[0]}: {exc}"
                print(f"not recorded: {topic} ({self.skipped[topic]})", file=sys.stderr)
                continue
            write = message_writer(self.writer, connection)
            self.counts[topic] = 0

            def record(data: bytes, topic: str = topic, write: Writes = write) -> None:
                write(time.time_ns(), data)
                self.counts[topic] += 1

            self.node.create_subscription(
                msg_type, topic, record, adapted_qos(publishers, 1000), raw=True
            )
            print(f"recording {topic} [{types[0]}]", file=sys.stderr, flush=True)


def _wanted(args: argparse.Namespace) -> re.Pattern[str] | set[str]:
    given = [bool(args.all), bool(args.topics), args.regex is not None]
    if sum(given) != 1:
        raise UsageError("give exactly one of -a (every topic), TOPIC..., or -e REGEX")
    if args.all:
        return re.compile("")
    if args.regex is not None:
        try:
            return re.compile(args.regex)
        except re.error as exc:
            raise UsageError(f"-e {args.regex!r} is not a regular expression: {exc}") from None
    return {t if t.startswith("/") else f"/{t}" for t in args.topics}


def closed(writer: Writer, failed: OSError | None) -> OSError | None:
    """Close the bag; the first error of the recording or of its closing (None: none)."""
    try:
        writer.close()
    except OSError as exc:
        return failed or exc
    return failed


@guarded
def cmd_bag_record(args: argparse.Namespace) -> int:
    wanted = _wanted(args)
    out = Path(args.output)
    if out.exists():
        raise UsageError(f"-o {out}: it exists; give a new directory (a bag is never overwritten)")
    if args.duration is not None and args.duration <= 0:
        raise UsageError(f"--duration {args.duration:g}: give a positive number of seconds")
    with ros_session(args.domain_id, "bag_record") as node:
        writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
        try:
            writer.open()
        except OSError as exc:  # nothing recorded yet: nothing to keep
            shutil.rmtree(out, ignore_errors=True)
            print(cannot_write(exc, out, f"record into -o {out} again"), file=sys.stderr)
            return EXIT_FAILED
        recorder = TopicRecorder(node, writer, wanted)
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        started = time.monotonic()
        failed: OSError | None = None
        try:
            set_chunk_compression(writer, args.compression)
            next_discovery = started
            while args.duration is None or time.monotonic() - started < args.duration:
                if time.monotonic() >= next_discovery:
                    recorder.discover()
                    next_discovery = time.monotonic() + DISCOVERY_PERIOD_S
                executor.spin_once(timeout_sec=0.05)
        except KeyboardInterrupt:
            pass  # Ctrl-C is how a recording ends
        except OSError as exc:  # a full disk, a removed or read-only directory
            failed = exc
        finally:
            executor.shutdown(timeout_sec=0)
            failed = closed(writer, failed)
    if failed is not None:  # the bag is unclosed: `bag recover` keeps its complete chunks
        if not any(p.stat().st_size for p in out.glob("*.mcap")):  # nothing to keep
            shutil.rmtree(out, ignore_errors=True)
            again = f"record into -o {out} again (nothing was recorded)"
            print(cannot_write(failed, out, again, kind="the bag "), file=sys.stderr)
            return EXIT_FAILED
        recover = f"run `binform bag recover {out}` (it keeps what was recorded before)"
        print(cannot_write(failed, out, recover, kind="the bag "), file=sys.stderr)
        return EXIT_FAILED
    total = sum(recorder.counts.values())
    print(
        f"recorded {total} messages on {len(recorder.counts)} topics in "
        f"{time.monotonic() - started:.1f} s to {out}",
        file=sys.stderr,
    )
    return EXIT_OK
