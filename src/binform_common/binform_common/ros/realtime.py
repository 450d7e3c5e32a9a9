"""The realtime driver: the same node-facing API as lockstep, driven by timers instead.

A node in ``mode: realtime`` declares its inputs with the same ``step_input``
(binform_common.ros.node); here each input keeps its latest sample (zero-order hold, with its
stamp; :class:`binform_common.timing.HoldBook`) instead of gating a step, and a
timer at the node's own rate (its ``dt`` parameter is its period in simulation time) calls
the same ``on_step`` with the values held. Nothing ever waits for a message:
a missing or late one is held, counted and aged.

Time: the plant sim is the clock master. Its timer runs on the steady clock at the plant
rate scaled by the real-time factor r; each tick integrates every plant step that is due
(floor(r x wall elapsed / dt), catching up after a late tick and counting it as an
overrun, at most MAX_CATCH_UP steps: beyond that the simulation falls behind wall time,
counted as ``sim_lag_s``, instead of a runaway of ever longer ticks), and it publishes
/clock with the odometry (every ``clock_period_s``). Every other
node's timer runs on the steady clock at its own rate x r; "now" is the last /clock it
received advanced by r x the steady time since it arrived, never by more than one clock
period (a clock synchronized to the plant's, as a robot's to a time server), and never
backwards. The age of an input at use is now minus its stamp. A node is finished once a
/clock at or past the run's end has arrived.

Each node publishes ``/binform/realtime/<node>`` (std_msgs/Float64MultiArray, labelled
:data:`DIAGNOSTICS`) once a simulated second and at the end, and prints one
``realtime`` report (binform_common.reports) that the launcher puts into run.json.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from rclpy.clock import Clock, ClockType
from std_msgs.msg import Float64MultiArray

from binform_common import topics, wire
from binform_common.inputs import Check, Decode, FromValues
from binform_common.local_bus import Receiver, step_input
from binform_common.reports import report as send_report
from binform_common.ros.hosted import DrivenNode
from binform_common.ros.qos import REALTIME_QOS
from binform_common.stamps import NS_PER_S
from binform_common.timing import HoldBook, TickClock, steps_due, wall_period_ns

FIRST_TICK = "realtime: acting from t = "  # logged once, when a node first acts
DIAGNOSTICS = (
    "ticks",
    "overruns",
    "lost_ticks",
    "not_ready",
    "stale",
    "held",
    "late",
    "expired",
    "age_mean",
    "age_p99",
    "age_max",
    "jitter_rms",
    "jitter_max",
    "stamp",
)
DIAGNOSTICS_PERIOD_NS = NS_PER_S  # simulated
MAX_CATCH_UP = 10  # plant steps one tick may integrate


class RealtimeDriver:
    """Zero-order-hold inputs and a steady-clock timer for one BinformNode."""

    step_qos = REALTIME_QOS
    one_writer = False  # a restarted node's old writer may linger on the graph for a moment
    watches_publishers = False  # likewise
    brief_close = True  # nothing waits for a late subscriber's acknowledgement

    def __init__(self, node: DrivenNode, clock_master: bool = False) -> None:
        self.node = node
        self.clock_master = clock_master
        self.r = float(node.parameter("real_time_factor", 1.0))
        self.period_ns = node.dt_ns
        self.end_ns = node.steps * node.dt_ns
        default_s = node.dt_ns * 1e-9
        self.input_period_ns = round(float(node.parameter("input_period_s", default_s)) * 1e9)
        self.clock_period_ns = round(float(node.parameter("clock_period_s", default_s)) * 1e9)
        self._clock_ns = -1  # the last /clock received
        self._clock_wall_ns = 0  # when it arrived (steady)
        timeout_s = float(node.parameter("input_timeout_s", 0.0))
        self.book = HoldBook(self.period_ns, round(timeout_s * 1e9))
        self.clock = TickClock(wall_period_ns(self.period_ns, self.r), self.r)
        self.now_ns = -1  # simulation time: the last /clock (the plant: its own time)
        self.done = False
        self._timer: Any = None
        self._wall0 = 0
        self.lag_ns = 0  # simulated time the clock master gave up to keep up (sim_lag_s)
        self._next_report_ns = 0
        codec = wire.Float64ArrayCodec(list(DIAGNOSTICS), [1] * len(DIAGNOSTICS))
        self._codec = codec
        self._diagnostics = node.control_publisher(
            Float64MultiArray, topics.realtime_diagnostics(node.name), REALTIME_QOS
        )

    # -- inputs -------------------------------------------------------------------------
    def input(
        self,
        topic: str,
        decode: Decode,
        check: Check,
        initial: Any = None,
        from_values: FromValues | None = None,
    ) -> Receiver:
        """A held input's delivery: its message decoded and checked by the node
        (``BinformNode.checked``), held from ``initial`` at t = 0 if given. Its messages
        come as bytes only (``from_values`` is lockstep's)."""
        slot = self.book.add(topic, self.input_period_ns, initial)
        hold, checked = self.book.receive, self.node.checked

        def receive(data: bytes) -> None:
            sec, nanosec, value = checked(topic, decode, check, data)
            hold(slot, sec * NS_PER_S + nanosec, value)

        return step_input(receive)

    def clock_follower(self) -> Callable[[int], None] | None:
        """Each /clock stamp: this node's simulation time (:meth:`on_clock`)."""
        return self.on_clock

    def on_clock(self, stamp_ns: int) -> None:
        """A /clock sample (nodes other than the plant sim)."""
        if stamp_ns > self._clock_ns:
            self._clock_ns, self._clock_wall_ns = stamp_ns, time.monotonic_ns()

    def _now(self, wall_ns: int) -> int:
        """Simulation time at ``wall_ns``: the last /clock, extrapolated (see the module)."""
        if self._clock_ns < 0:
            return -1
        ahead = min(int((wall_ns - self._clock_wall_ns) * self.r), self.clock_period_ns)
        return max(self.now_ns, self._clock_ns + ahead)

    # -- the timer ----------------------------------------------------------------------
    def start(self) -> None:
        """Start ticking (after the start-up barrier)."""
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._wall0 = time.monotonic_ns()
        if self.clock_master:
            self.now_ns = 0
            self.node.stepped()  # publishes the state and /clock of t = 0
        period_s = self.clock.period_wall_ns * 1e-9
        tick = self._tick_master if self.clock_master else self._tick
        on_timer = self.node.host.callback(tick)
        self._timer = self.node.node.create_timer(period_s, on_timer, clock=steady)

    def _tick(self) -> None:
        wall = time.monotonic_ns()
        self.clock.tick(wall)
        now = self.now_ns = self._now(wall)
        if now < 0:
            self.book.not_ready += 1
            return
        if self._clock_ns >= self.end_ns:
            self._finish()
            return
        if now >= self.end_ns:
            return  # the end is near: wait for the plant's last /clock
        values = self.book.use(now)
        if values is not None:
            if self.node.k == 0:
                print(f"{FIRST_TICK}{now * 1e-9:.3f} s", flush=True)
            node = self.node
            node.stamp = divmod(now, NS_PER_S)
            node.on_step(values)
            node.k += 1
        self.clock.worked(time.monotonic_ns() - wall)
        self._maybe_report(now)

    def _tick_master(self) -> None:
        """The plant sim: integrate every step that is due, then publish."""
        wall = time.monotonic_ns()
        self.clock.tick(wall)
        node = self.node
        due = min(node.steps, steps_due(wall - self._wall0, self.r, self.period_ns))
        if due - node.k > MAX_CATCH_UP:  # fall behind instead of running away
            behind = due - node.k - MAX_CATCH_UP
            self.lag_ns += behind * self.period_ns
            self._wall0 += round(behind * self.period_ns / self.r)
            due = node.k + MAX_CATCH_UP
        while node.k < due:
            t_ns = node.k * self.period_ns
            values = self.book.use(t_ns)
            node.stamp = divmod(t_ns, NS_PER_S)
            node.on_step(values if values is not None else [])
            node.k += 1
            self.now_ns = node.k * self.period_ns
            node.stamp = divmod(self.now_ns, NS_PER_S)
            node.stepped()
        self.clock.worked(time.monotonic_ns() - wall)
        self._maybe_report(self.now_ns)
        if node.k >= node.steps:
            self._finish()

    def _maybe_report(self, now_ns: int) -> None:
        if now_ns >= self._next_report_ns:
            self._next_report_ns = now_ns + DIAGNOSTICS_PERIOD_NS
            self._publish_diagnostics(now_ns)

    def _publish_diagnostics(self, now_ns: int) -> None:
        totals, age, ticks = self.book.totals(), self.book.age().summary(), self.clock.summary()
        self._diagnostics.publish(
            self._codec.encode(
                (
                    float(ticks["ticks"]),
                    float(ticks["overruns"]),
                    float(ticks["lost_ticks"]),
                    float(totals["not_ready"]),
                    float(totals["stale"]),
                    float(totals["held"]),
                    float(totals["late"]),
                    float(totals["expired"]),
                    float(age["mean_s"]),
                    float(age["p99_s"]),
                    float(age["max_s"]),
                    float(ticks["jitter_rms_s"]),
                    float(ticks["jitter_max_s"]),
                    max(now_ns, 0) * 1e-9,
                )
            )
        )

    def _finish(self) -> None:
        if self.done:
            return
        self.done = True
        if self._timer is not None:
            self._timer.cancel()
        self._publish_diagnostics(max(self.now_ns, 0))

    # -- state for the host -------------------------------------------------------------
    def finished(self) -> bool:
        return self.done

    def progress(self) -> object:
        return self.now_ns

    def awaits(self) -> list[str]:
        """/clock (a follower's time), and the inputs never received."""
        if self.now_ns < 0:
            return [topics.CLOCK]
        return self.book.missing() + ([] if self.clock_master else [topics.CLOCK])

    def waiting_for(self) -> str:
        if self.now_ns < 0:
            return "the first /clock"
        missing = self.book.missing()
        return (
            f"t = {self.now_ns * 1e-9:.3f} s of {self.end_ns * 1e-9:g} s"
            + (f"; never received: {', '.join(missing)}" if missing else "")
            + ("" if self.clock_master else " (/clock)")
        )

    def stats(self) -> dict[str, Any]:
        """What run.json records for this node."""
        return {
            "rate_hz": NS_PER_S / self.period_ns,
            "real_time_factor": self.r,
            "sim_time_s": max(self.now_ns, 0) * 1e-9,
            **({"sim_lag_s": self.lag_ns * 1e-9} if self.clock_master else {}),
            **self.clock.summary(),
            **self.book.totals(),
            "age_at_use": self.book.age().summary(),
            "inputs": {
                h.topic: {**h.counts(), "age_at_use": h.age.summary()} for h in self.book.inputs
            },
        }

    def report(self) -> None:
        """Its statistics, reported to the launcher (binform_common.reports)."""
        send_report("realtime", nodes={self.node.name: self.stats()})


class RealtimeObserver:
    """Realtime's driver of a node on no timer (TIMED = False: the recorder), which takes
    what arrives and decides for itself when it is done; it has no diagnostics topic."""

    step_qos = REALTIME_QOS
    one_writer = RealtimeDriver.one_writer
    watches_publishers = RealtimeDriver.watches_publishers
    brief_close = RealtimeDriver.brief_close

    def __init__(self, node: DrivenNode) -> None:
        self.node = node

    def input(
        self,
        topic: str,
        decode: Decode,
        check: Check,
        initial: Any = None,
        from_values: FromValues | None = None,
    ) -> Receiver:
        """An observer has no held inputs: it subscribes to what it takes itself."""
        raise TypeError(f"{self.node.name}: an observer declares no step inputs")

    def clock_follower(self) -> Callable[[int], None] | None:
        return None

    def start(self) -> None:
        """No timer."""

    def finished(self) -> bool:
        return True

    def progress(self) -> object:
        return None

    def waiting_for(self) -> str:
        return "nothing"

    def awaits(self) -> list[str]:
        return []

    def report(self) -> None:
        """Nothing measured."""
