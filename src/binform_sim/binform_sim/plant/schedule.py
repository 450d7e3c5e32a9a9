"""When the plant sim publishes a step: its lockstep and realtime schedules, one of them
chosen once by the node's ``mode`` (binform_sim.plant.node), so that the node does not
branch on the mode.

Lockstep (:class:`LockstepSchedule`): step k is published once the agents' commands of step
k - 1 are integrated (the lockstep driver calls ``stepped``), the recorder holds all but
``max_lead`` steps (flow control on /binform/recorded) and, with ``pace`` > 0, its wall time
k dt / pace (from step 0) has come. Realtime (:class:`RealtimeSchedule`): the realtime
driver's timer integrates what is due; the state and /clock go out every ``odom_every``
plant steps and at the end, and nothing waits for the recorder.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Protocol

from std_msgs.msg import UInt64

from binform_common import topics
from binform_common.ros.hosted import Driver


class PlantSimNode(Protocol):
    """What a schedule uses of the plant sim (binform_sim.plant.node.PlantSimNode)."""

    k: int
    steps: int
    dt: float  # the plant step, s
    recorded: bool
    driver: Driver

    @property
    def started(self) -> bool: ...

    def parameter(self, name: str, default: Any = None) -> Any: ...

    def control_subscription(
        self, msg_type: type, topic: str, callback: Callable[[Any], None]
    ) -> object: ...

    def timer(self, period_s: float, callback: Callable[[], None]) -> None: ...

    def publish_step(self) -> None: ...

    def report_progress(self, now: float) -> None: ...

    def report_end(self, done: int, now: float) -> None: ...


PROGRESS_PERIOD_S = 0.25
PACE_TICK_S = 0.01  # --pace: how late a paced step may be published, at most


class LockstepSchedule:
    """Step k after step k - 1's commands, the recorder's flow control and ``pace``."""

    def __init__(self, plant: PlantSimNode) -> None:
        self.plant = plant
        self.max_lead = int(plant.parameter("max_lead", 200))
        self.pace = float(plant.parameter("pace", 0.0))  # sim s per wall s at most; 0: none
        self.recorder_done = -1  # the last step fully recorded
        self._published = -1  # the last step published
        self._paced_from = 0.0
        if plant.recorded:
            plant.control_subscription(UInt64, topics.RECORDED, self._on_recorded)

    def _on_recorded(self, msg: UInt64) -> None:
        self.recorder_done = int(msg.data) - 1
        self.publish_if_due()

    def begin(self) -> None:
        """Publish step 0 (with ``pace``, a timer publishes each step once it is due)."""
        self._paced_from = time.monotonic()
        if self.pace > 0:
            self.plant.timer(min(self.plant.dt / self.pace, PACE_TICK_S), self.publish_if_due)
        self.publish_if_due()

    def publish_if_due(self) -> None:
        """Publish step k once the last one is answered, the recorder is close enough and,
        paced, its wall time k dt / pace has come."""
        plant = self.plant
        if self._published == plant.k or plant.k > plant.steps or not plant.started:
            return
        if self.recorder_behind():
            return  # the recorder's next report (_on_recorded) publishes it
        if self.pace > 0 and not self._paced_due():
            return
        plant.publish_step()
        self._published = plant.k

    def recorder_behind(self) -> bool:
        """Flow control: step k waits until the recorder is within max_lead steps of it."""
        return self.plant.recorded and self.plant.k - self.recorder_done > self.max_lead

    def _paced_due(self) -> bool:
        """--pace: whether step k's wall time k dt / pace (from step 0) has come. A step more
        than a tick late moves the schedule instead of being caught up at full speed, so the
        run never goes faster than the pace over more than one tick (PACE_TICK_S)."""
        due = self._paced_from + self.plant.k * self.plant.dt / self.pace
        now = time.monotonic()
        if now < due:
            return False
        if now > due + PACE_TICK_S:
            self._paced_from += now - due
        return True

    def stepped(self) -> None:
        """After step k - 1's commands were integrated: progress, then step k when due."""
        plant, now = self.plant, time.monotonic()
        if plant.k > plant.steps:
            plant.report_end(plant.k, now)
            return
        plant.report_progress(now)
        self.publish_if_due()

    def awaits(self) -> list[str]:
        """The recorder's progress (flow control), nothing (--pace), or the commands."""
        if self.recorder_behind():
            return [topics.RECORDED]
        if self.pace > 0 and self._published != self.plant.k:
            return []
        return self.plant.driver.awaits()

    def waiting_for(self) -> str:
        plant = self.plant
        if self.recorder_behind():
            return f"the recorder (at step {self.recorder_done}) to catch up with step {plant.k}"
        if self.pace > 0 and self._published != plant.k:
            return f"the wall time of step {plant.k} (--pace {self.pace:g})"
        return "commands of " + plant.driver.waiting_for()


class RealtimeSchedule:
    """The realtime driver's timer integrates what is due (binform_common.ros.realtime);
    this publishes the state every ``odom_every`` plant steps and reports progress."""

    recorder_done = -1  # realtime never waits for the recorder

    def __init__(self, plant: PlantSimNode) -> None:
        self.plant = plant
        self.odom_every = int(plant.parameter("odom_every", 1))

    def begin(self) -> None:
        """Nothing: the driver's start publishes the state of t = 0."""

    def stepped(self) -> None:
        """After integrating to t_k (or at t = 0): the state and /clock every odom_every
        steps and at the end, progress lines for the launcher."""
        plant = self.plant
        if plant.k % self.odom_every == 0 or plant.k >= plant.steps:
            plant.publish_step()
        now = time.monotonic()
        if plant.k >= plant.steps:
            plant.report_end(plant.k + 1, now)
        else:
            plant.report_progress(now)

    def awaits(self) -> list[str]:
        return self.plant.driver.awaits()

    def waiting_for(self) -> str:
        return self.plant.driver.waiting_for()


SCHEDULES: dict[str, type[LockstepSchedule | RealtimeSchedule]] = {
    "lockstep": LockstepSchedule,
    "realtime": RealtimeSchedule,
}
