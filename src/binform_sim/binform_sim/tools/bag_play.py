"""``binform bag play``: ros2 bag play on rosbags + rclpy.

``bag play`` republishes the recorded CDR bytes untouched (``publisher.publish(bytes)``) on
the recorded topics and types, paced by the recorded timestamps (which are simulation time
in a binform bag) scaled by ``--rate`` (0: as fast as possible), and keeps /clock advancing
with the replay: the recorded /clock if the bag has one, else a synthesized one at every new
timestamp. A binform bag of a namespaced run (``binform run --namespace team_a``) replays on
its own names, its clock /team_a/clock.

Exit codes: 0 success, 1 playback failed (no subscriber in time, a publisher error), 2 invalid
input (not a bag, bad arguments), 130 interrupted (Ctrl-C, no traceback).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rclpy._rclpy_pybind11 import RCLError
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from binform_common import topics as run_topics
from binform_common.exit_codes import EXIT_OK
from binform_common.parameters import ParameterError
from binform_common.ros.message_types import message_class
from binform_common.wire import ClockCodec
from binform_sim.bag.locate import NotABag, open_reader, resolve_bag
from binform_sim.bag.reader import BagError, read_raw, scenario_of
from binform_sim.scenario.model import ScenarioError
from binform_sim.tools.session import InspectError, UsageError, guarded, ros_session
from binform_sim.view.config import view_parameters
from binform_sim.view.process import ViewError, ViewProcess

CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
SCENARIO_TOPIC = "/binform/scenario"
LATCHED_TOPICS = ("/binform/scenario", "/binform/ready", "/binform/recorded")
PROGRESS_PERIOD_S = 1.0
ACK_BUDGET_S = 30.0  # a loaded subscriber may take this long to take the tail; 0 when it has
MATCH_GRACE_S = 0.5  # our side sees a match before the subscriber's side does
PATIENCE_S = 30.0  # a subscriber that refuses every sample that long fails the replay


def replay_qos(connection: Any) -> Any:
    """The QoS to offer for a recorded topic: the recorded offer if the bag has one; latched
    binform topics transient local; everything else reliable, volatile, KEEP_ALL (nothing a
    matched subscriber can lose, as in a run)."""

    offered = list(getattr(connection.ext, "offered_qos_profiles", []) or [])
    reliable = True
    latched = any(connection.topic.endswith(topic) for topic in LATCHED_TOPICS)
    if offered:
        reliable = all(q.reliability.name != "BEST_EFFORT" for q in offered)
        latched = all(q.durability.name == "TRANSIENT_LOCAL" for q in offered)
    reliability = ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT
    if latched:
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=max(1, connection.msgcount),
            reliability=reliability,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL,
        reliability=reliability,
        durability=DurabilityPolicy.VOLATILE,
    )


@dataclass
class PlayPlan:
    """What to replay: the connections, and whether to synthesize the clock (/clock, or a
    namespaced binform run's /NAMESPACE/clock: ``clock_topic``)."""

    connections: list[Any]
    synthesize_clock: bool
    start: int
    end: int
    clock_topic: str = CLOCK_TOPIC
    namespace: str = run_topics.ROOT  # a binform run's (binform_common.topics.namespace_of)


def plan(reader: Any, topics: Sequence[str] | None, clock: bool) -> PlayPlan:
    """The connections to replay. /clock: replayed if the bag has it and --clock (even if
    --topics leaves it out), synthesized if it has none, dropped with --no-clock."""
    connections = list(reader.connections)
    available = sorted({c.topic for c in connections})
    namespace = run_topics.namespace_of(available) or run_topics.ROOT
    clock_topic = run_topics.namespaced(namespace, CLOCK_TOPIC)
    if topics:
        wanted = {t if t.startswith("/") else "/" + t for t in topics}
        missing = sorted(wanted - set(available))
        if missing:
            raise UsageError(
                f"the bag has no topic {', '.join(missing)}; it has {', '.join(available)}"
            )
        if clock:
            wanted.add(clock_topic)
        connections = [c for c in connections if c.topic in wanted]
    if not clock:
        connections = [c for c in connections if c.topic != clock_topic]
    has_clock = any(c.topic == clock_topic for c in connections)
    count = reader.message_count
    return PlayPlan(
        connections,
        clock and not has_clock,
        reader.start_time if count else 0,
        reader.end_time - 1 if count else 0,
        clock_topic,
        namespace,
    )


class Player:
    """Publishes a bag's messages with their recorded timing on one rclpy node."""

    def __init__(self, node: Any, reader: Any, play: PlayPlan, rate: float, quiet: bool) -> None:

        self.reader, self.play, self.rate, self.quiet = reader, play, rate, quiet
        self.node = node
        self.publishers: dict[int, Any] = {}
        for c in play.connections:
            try:
                msg_class = message_class(c.msgtype)
            except ValueError:
                raise InspectError(
                    f"message type {c.msgtype} of {c.topic} is not installed "
                    f"in this Python environment; install its package or "
                    f"leave the topic out with --topics"
                ) from None
            self.publishers[c.id] = node.create_publisher(msg_class, c.topic, replay_qos(c))
        self.clock = None
        if play.synthesize_clock:
            self.clock = node.create_publisher(
                message_class(CLOCK_TYPE),
                play.clock_topic,
                QoSProfile(
                    history=HistoryPolicy.KEEP_ALL,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE,
                ),
            )
        self._clock_codec = ClockCodec()
        self.sent = 0

    def all_publishers(self) -> list[Any]:
        return [*self.publishers.values(), *([self.clock] if self.clock else [])]

    def wait_for_subscribers(self, timeout: float) -> None:
        """Until every replayed topic has a subscription; InspectError after ``timeout``."""
        deadline = time.monotonic() + timeout
        while True:
            lonely = sorted(
                p.topic_name for p in self.all_publishers() if p.get_subscription_count() < 1
            )
            if not lonely:
                # Data sent before the subscriber has matched us too would only arrive with
                # the writer's next heartbeat (Fast DDS: 3 s), so give it a moment.
                time.sleep(MATCH_GRACE_S)
                return
            if time.monotonic() > deadline:
                raise InspectError(
                    f"no subscriber within {timeout:g} s on "
                    f"{', '.join(lonely[:5])}{' ...' if len(lonely) > 5 else ''}; "
                    f"start the subscribers first, narrow --topics, or drop "
                    f"--wait-for-subscribers"
                )
            time.sleep(0.05)

    def play_once(self) -> int:
        """One pass over the bag; the number of messages published (``sent`` counts every
        pass's, also of a pass cut short by Ctrl-C)."""
        publishers, publish_clock, rate = self.publishers, self.clock, self.rate
        encode = self._clock_codec.encode
        t0, wall0 = self.play.start, time.monotonic()
        last_stamp, next_report, before = None, wall0 + PROGRESS_PERIOD_S, self.sent
        total = sum(c.msgcount for c in self.play.connections)
        for connection, stamp, data in self.reader.messages(connections=self.play.connections):
            if stamp != last_stamp:
                if rate > 0:
                    delay = wall0 + (stamp - t0) * 1e-9 / rate - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                if publish_clock is not None:
                    publish_waiting(publish_clock, encode(*divmod(stamp, 1_000_000_000)))
                last_stamp = stamp
            publish_waiting(publishers[connection.id], data)
            self.sent += 1
            sent = self.sent - before
            if not self.quiet and sent % 256 == 0 and time.monotonic() >= next_report:
                next_report = time.monotonic() + PROGRESS_PERIOD_S
                print(
                    f"played {sent}/{total} messages, bag time "
                    f"{(stamp - t0) * 1e-9:.3f}/{(self.play.end - t0) * 1e-9:.3f} s",
                    file=sys.stderr,
                    flush=True,
                )
        return self.sent - before

    def wait_for_acks(self, budget: float = ACK_BUDGET_S) -> None:
        """Give subscribers the time to acknowledge the tail of the replay (a writer that
        exits first takes what they have not received with it); say which topics are still
        unacknowledged after ``budget`` s."""
        deadline = time.monotonic() + budget
        late = []
        for pub in self.all_publishers():
            if pub.qos_profile.reliability != ReliabilityPolicy.RELIABLE:
                continue
            left = max(0.0, deadline - time.monotonic())
            if not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                late.append(pub.topic_name)
        if late:
            print(
                f"note: after {budget:g} s a subscriber still had not acknowledged the last "
                f"messages on {', '.join(sorted(late))}; it may miss them",
                file=sys.stderr,
                flush=True,
            )


def publish_waiting(publisher: Any, data: Any, patience_s: float = PATIENCE_S) -> None:
    """Publish; while a reliable subscriber's full history refuses the sample (the writer
    blocks for its max_blocking_time, then rmw raises "cannot publish data"), try again,
    as ros2 bag play waits for a slow subscriber. InspectError after ``patience_s`` of
    refusals in a row."""
    refused_since = None
    while True:
        try:
            publisher.publish(data)
            return
        except RCLError as exc:
            if "cannot publish data" not in str(exc):
                raise
            now = time.monotonic()
            refused_since = refused_since or now
            if now - refused_since > patience_s:
                raise InspectError(
                    f"{publisher.topic_name}: a subscriber took no message for "
                    f"{patience_s:g} s (its history is full); it is stuck or too slow for "
                    f"--rate"
                ) from None
            time.sleep(0.001)  # rmw blocked already; do not spin if it did not


def view_of(bag: Path, reader: Any, play: PlayPlan, port: int, quiet: bool) -> ViewProcess:
    """The view of a replay (``--view PORT``): the scene from the bag's own scenario, the
    replayed topics as channels. Not started yet; UsageError if the bag cannot have one."""
    try:
        scenario_topic = run_topics.namespaced(play.namespace, SCENARIO_TOPIC)
        raw = read_raw(bag, {scenario_topic})
        scenario = scenario_of({SCENARIO_TOPIC: raw.get(scenario_topic, [])}, bag)
    except (BagError, ScenarioError) as exc:
        raise UsageError(f"--view needs a binform bag: {exc}") from None
    replayed = [(c.topic, c.msgtype) for c in play.connections if c.topic != scenario_topic]
    if play.synthesize_clock:
        replayed.insert(0, (play.clock_topic, CLOCK_TYPE))
    try:
        params = view_parameters(scenario, replayed, port=port, namespace=play.namespace)
    except ParameterError as exc:
        raise UsageError(f"--view {port}: {exc}") from None
    workdir = Path(tempfile.mkdtemp(prefix="binform_view_"))
    return ViewProcess(params, workdir / "view.yaml", None if quiet else sys.stderr)


@guarded
def cmd_bag_play(args: argparse.Namespace) -> int:
    if args.rate < 0:
        raise UsageError(
            f"--rate {args.rate:g}: give a positive factor, or 0 for as fast as possible"
        )
    if args.delay < 0:
        raise UsageError(f"--delay {args.delay:g}: give 0 or more seconds")
    try:
        bag = resolve_bag(args.bag)
        reader = open_reader(bag)
    except NotABag as exc:
        raise UsageError(str(exc)) from None
    view: ViewProcess | None = None
    try:
        play = plan(reader, args.topics, args.clock)
        if args.view is not None:
            view = view_of(bag, reader, play, args.view, args.quiet)
        with ros_session(args.domain_id, "bag_play") as node:
            if view is not None:
                try:
                    url = view.start(dict(os.environ))  # the session's domain and discovery
                except ViewError as exc:
                    raise InspectError(str(exc)) from None
                print(f"live view: {url} (Foxglove: Open connection)", file=sys.stderr, flush=True)
            player = Player(node, reader, play, args.rate, args.quiet)
            if args.wait_for_subscribers:
                player.wait_for_subscribers(args.timeout)
            time.sleep(args.delay)
            started = time.monotonic()
            try:
                while True:
                    player.play_once()
                    if not args.loop:
                        break
                wall = time.monotonic() - started
                player.wait_for_acks()
                acks = time.monotonic() - started - wall
            except KeyboardInterrupt:
                print(f"stopped after {player.sent} messages", file=sys.stderr, flush=True)
                raise
    finally:
        reader.close()
        if view is not None:
            view.stop()
            shutil.rmtree(view.params_file.parent, ignore_errors=True)
    topics = len(play.connections) + (1 if play.synthesize_clock else 0)
    print(
        f"played {player.sent} messages on {topics} topics of {bag} in {wall:.2f} s "
        f"({player.sent / wall if wall > 0 else 0:.0f} msg/s"
        f"{f', {play.clock_topic} synthesized' if play.synthesize_clock else ''}"
        f"{f'; {acks:.1f} s more until subscribers acknowledged' if acks > 0.1 else ''})",
        file=sys.stderr,
    )
    return EXIT_OK
