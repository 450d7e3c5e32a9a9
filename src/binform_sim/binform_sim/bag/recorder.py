"""The recorder node: every topic of a run, as received (raw CDR), into a rosbag2/MCAP bag.

Subscriptions are ``raw=True`` and the bytes go to rosbags' writer untouched (through
:func:`binform_sim.bag.fast_write.message_writer`). Each message is
logged at its own simulation stamp (the header stamp; the clock value for /clock; the last
element, the stamp, of a controller state), so a bag is the same on every run and replays on
sim time. The recorder writes the scenario itself into the bag, as one /binform/scenario
message (std_msgs/String) at t = 0, so that a bag explains itself: no node of the loop
publishes it (the plant sim must not know z*). It reports on /binform/recorded how many
steps it holds on every step topic, which the plant sim's flow control waits on, and closes
the bag (MCAP summary,
metadata.yaml) when every topic holds every step, or on SIGINT/SIGTERM after draining what
is still in flight.

What it waits for and when it is done is its recording's (binform_sim.bag.recording:
lockstep or realtime, chosen once by the mode).

In a component container (lockstep) what the hosted publishers send is not handed over one
message at a time: the bus appends each message to its topic's list at once (a receiver of
stored bytes, binform_common.local_bus), and :meth:`RecorderNode.flush` writes the lists in batches
(:func:`binform_sim.bag.fast_write.batch_writer`) before anything reads the counts (the
progress report every REPORT_PERIOD_S, the end, a stall) and once the last step's clock is
in. Messages DDS brings (publishers in other processes) are written as they come.
"""

from __future__ import annotations

import struct
import sys
from collections.abc import Callable
from pathlib import Path

from rosbags.interfaces import Connection
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import UInt64

from binform_common import topics, wire
from binform_common.local_bus import step_input, stored_bytes
from binform_common.reports import report
from binform_common.ros.errors import RunError
from binform_common.ros.host import Host, run_node
from binform_common.ros.message_types import message_class
from binform_common.ros.node import BinformNode
from binform_sim.bag.compression import DEFAULT, set_chunk_compression
from binform_sim.bag.fast_write import BatchWrite, batch_writer, message_writer
from binform_sim.bag.recording import RECORDINGS, LockstepRecording, RealtimeRecording

DRAIN_IDLE_S = 0.5
DRAIN_MAX_S = 5.0  # within the launcher's grace period (GRACE_S)
REPORT_PERIOD_S = 0.01


def incomplete_text(counts: dict[str, int], steps: int, shown: int = 5) -> str:
    """One short line for the topics that do not hold all ``steps`` steps: the ``shown``
    fewest, with their counts (a run of 200 agents has about 1,000 topics)."""
    fewest = sorted(counts.items(), key=lambda item: (item[1], item[0]))[:shown]
    listed = ", ".join(f"{topic} {count}" for topic, count in fewest)
    more = f" (the fewest: {listed}, ...)" if len(counts) > shown else f": {listed}"
    return f"{len(counts)} topics hold fewer than {steps} steps{more}"


class RecorderNode(BinformNode):
    TIMED = False  # realtime: it takes what arrives, on no timer of its own

    def __init__(self, host: Host, cli_args: list[str] | None = None) -> None:
        super().__init__(host, "recorder", cli_args)
        names, types = self.parameter("topics"), self.parameter("types")
        self.path = Path(self.parameter("bag"))
        typestore = get_typestore(Stores.ROS2_JAZZY)
        self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        set_chunk_compression(self.writer, str(self.parameter("compression", DEFAULT)))
        # the bag holds the graph's names: a namespaced run's /team_a/clock, ... (its own
        # topics only; binform_sim.bag.reader reads them back in the run's names)
        scenario = self.writer.add_connection(
            self.graph_name(topics.SCENARIO), topics.STRING_TYPE, typestore=typestore
        )
        self.writer.write(scenario, 0, wire.string_message(str(self.parameter("scenario_yaml"))))
        self.counts: dict[str, int] = {}
        self.total = 0
        self.write_error: OSError | None = None
        self.foreign: dict[str, int] = {}  # messages not of this run, per topic
        self.expected_total = len(names) * (self.steps + 1)
        self.end_ns = self.steps * self.dt_ns
        self.clock_ns = -1  # the last /clock recorded
        self._stamps: dict[str, Callable[[bytes], int]] = {}
        # what it waits for, when it is done: chosen once, by the mode
        self.recording: LockstepRecording | RealtimeRecording = RECORDINGS[self.mode](self)
        # in a container: each topic's messages from hosted publishers, not yet written
        batched = self.recording.batches and host.in_process
        # (topic, its list, its batch write, its per-message record)
        self._batches: list[tuple[str, list[bytes], BatchWrite, Callable[[bytes], None]]] = []
        self._clock_batch: list[bytes] = []
        for topic, msgtype in zip(names, types):
            connection = self.writer.add_connection(
                self.graph_name(topic), msgtype, typestore=typestore
            )
            self.counts[topic] = 0
            self._stamps[topic] = wire.stamp_reader(msgtype)
            callback = self._writer_for(topic, connection, self._stamps[topic])
            batch: list[bytes] = self._clock_batch if topic == topics.CLOCK else []
            if batched:
                write_all = batch_writer(self.writer, connection)
                self._batches.append((topic, batch, write_all, callback))
            hosted = stored_bytes(batch.append) if batched else step_input(callback)
            self.subscription(message_class(msgtype), topic, hosted, from_dds=callback)
        self._progress = self.control_publisher(UInt64, topics.RECORDED)
        self._reported = -1
        self.timer(REPORT_PERIOD_S, self._report)

    def _writer_for(
        self, topic: str, connection: Connection, stamp: Callable[[bytes], int]
    ) -> Callable[[bytes], None]:
        write, counts, dt_ns = message_writer(self.writer, connection), self.counts, self.dt_ns
        tolerance = self.recording.tolerance_ns
        is_clock = topic == topics.CLOCK

        def record(data: bytes) -> None:
            if self.write_error is not None:
                return
            ns = stamp(data)
            if abs(ns - counts[topic] * dt_ns) > tolerance:  # not the next step
                self._foreign(topic, ns)
                return
            try:
                write(ns, data)
            except OSError as exc:  # a full disk, a removed or read-only directory
                raise self._cannot_write(exc) from None
            counts[topic] += 1
            self.total += 1
            if is_clock and ns > self.clock_ns:
                self.clock_ns = ns

        return record

    def _cannot_write(self, exc: OSError) -> RunError:
        self.write_error = exc
        report("unwritable", file=str(self.path), errno=exc.errno, error=exc.strerror)
        return RunError(
            f"recorder: cannot write the bag {self.path}: {exc.strerror}; it holds "
            f"the steps written before (`binform bag recover` rebuilds it)"
        )

    def flush(self) -> None:
        """Write what hosted publishers handed over since the last flush, each topic's
        messages in one batch; a message not stamped with its topic's next step is not
        recorded (as :meth:`_writer_for`'s; a hosted publisher never sends one)."""
        if self.write_error is not None:
            return
        counts, dt_ns, tolerance = self.counts, self.dt_ns, self.recording.tolerance_ns
        for topic, batch, write_all, record in self._batches:
            if not batch:
                continue
            taken = batch[:]
            batch.clear()  # the same list: the bus appends to it
            stamp, first = self._stamps[topic], counts[topic]
            stamps = [stamp(data) for data in taken]
            if any(abs(ns - (first + i) * dt_ns) > tolerance for i, ns in enumerate(stamps)):
                for data in taken:  # one at a time: the others are still recorded
                    record(data)
                continue
            try:
                write_all(stamps, taken)
            except OSError as exc:
                raise self._cannot_write(exc) from None
            counts[topic] = first + len(taken)
            self.total += len(taken)

    def foreign_message(self, topic: str, data: bytes) -> None:
        """Another participant's message on a topic whose publisher is hosted with the
        recorder (binform_common.ros.transport): never recorded, whatever its stamp."""
        try:
            ns = self._stamps[topic](data)
        except (struct.error, OverflowError):
            ns = -1
        self._foreign(topic, ns)

    def _foreign(self, topic: str, ns: int) -> None:
        """A message that is not this run's next step on ``topic`` (a foreign publisher on
        the domain): not recorded; logged once per topic."""
        self.foreign[topic] = self.foreign.get(topic, 0) + 1
        if self.foreign[topic] == 1:
            self.log.warning(
                f"not recorded: a message on {self.graph_name(topic)} stamped {ns / 1e9:.9f} s "
                f"while this run is at step {self.counts[topic]}{self.publishers_note(topic)}"
            )

    def short(self) -> dict[str, int]:
        """Topics that do not yet hold every step, with their counts."""
        self.flush()
        return {t: c for t, c in self.counts.items() if c < self.steps + 1}

    def clock_batched(self) -> int:
        """/clock messages handed over and not yet written."""
        return len(self._clock_batch)

    def awaits(self) -> list[str]:
        return self.recording.awaits()

    def waiting_for(self) -> str:
        return self.recording.waiting_for()

    def recorded_steps(self) -> int:
        self.flush()
        return min(self.counts.values())

    def _report(self) -> None:
        done = self.recorded_steps()
        if done != self._reported:
            self._reported = done
            self._progress.publish(UInt64(data=done))

    def finished(self) -> bool:
        return self.recording.finished()

    def progress(self) -> object:
        self.flush()
        return self.total

    def stalls_count(self) -> bool:
        return self.recorded_steps() > 0

    def _drain(self) -> None:
        """After a stop or a failure (realtime: always): keep taking messages until none of
        this run came for DRAIN_IDLE_S, for DRAIN_MAX_S at most (foreign traffic never keeps
        it going)."""
        self.host.drain_until_quiet(self.recording.drains, self.progress, DRAIN_IDLE_S, DRAIN_MAX_S)
        self.take_pending()  # whatever the executor has not dispatched yet
        self.flush()

    def end(self) -> None:
        """Drain what is still in flight if the run ended early, then close the bag."""
        try:
            if self.recording.drains() and self.write_error is None:
                self._drain()
        finally:
            try:
                self.flush()
            except RunError as exc:  # the disk filled up: the bag is left for recovery
                print(f"{exc}", flush=True)
            try:
                self.writer.close()
            except OSError as exc:  # the summary did not fit either: left for recovery
                print(f"recorder: cannot close the bag: {exc.strerror}", flush=True)
        short = self.recording.incomplete()
        print(
            f"recorded {sum(self.counts.values()) + 1} messages"
            + (f"; {incomplete_text(short, self.steps + 1)}" if short else "")
            + (f"; not recorded (not of this run): {self.foreign}" if self.foreign else ""),
            flush=True,
        )


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_node(RecorderNode, argv))


if __name__ == "__main__":
    main()
