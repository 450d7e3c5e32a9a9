"""The plant simulator node: drives the lockstep loop and publishes the simulation clock.

Step k: publish every /agent_i/odom (pose x_i, twist x_i' over the last step), every
/agent_i/velocity_error (y_i = xi_i) and /clock = t_k; once every agent's /agent_i/cmd_vel
and /agent_i/force stamped t_k are in, integrate each plant over [t_k, t_k + dt) with them
held (binform_sim.plant.dynamics) and publish step k+1. Before step 0 it waits until every
expected node has announced itself on /binform/ready and every node added to the run
(parameter ``observers``) is on the ROS graph, and it never runs more than
``max_lead`` steps ahead of the recorder; with ``pace`` > 0 it publishes step k no earlier
than k dt / pace wall seconds after step 0, and lets a late step move that schedule instead
of catching up (the same run, slower). It prints
``progress K_DONE K`` lines on stdout for the launcher.
"""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np
from geometry_msgs.msg import TwistStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String, UInt64

from binform_common import topics, wire
from binform_common.inputs import finite_problem
from binform_common.reports import report
from binform_common.ros.host import Host, run_node
from binform_common.ros.node import BinformNode
from binform_common.ros.qos import READY_QOS
from binform_sim.plant.config import from_parameters
from binform_sim.plant.dynamics import TeamPlant

PROGRESS_PERIOD_S = 0.25
PACE_TICK_S = 0.01  # --pace: how late a paced step may be published, at most


class PlantSimNode(BinformNode):
    CLOCK_MASTER = True  # realtime: its timer makes simulation time and publishes /clock

    def __init__(self, host: Host, cli_args: list[str] | None = None) -> None:
        super().__init__(host, "plant_sim", cli_args)
        self.cfg = cfg = from_parameters(self.parameters())
        self.max_lead = int(self.parameter("max_lead", 200))
        self.pace = float(self.parameter("pace", 0.0))  # sim s per wall s at most; 0: none
        self.peers = set(self.parameter("peers"))
        # nodes added to the run (LaunchDescription.add_node): step 0 waits for them too
        namespace = self.node.get_namespace()
        observers = self.parameter("observers", [])
        self._unseen = [topics.fully_qualified(namespace, name) for name in observers]
        self.recorded = bool(self.parameter("recorded", False))
        recorder = 1 if self.recorded else 0
        n, p = cfg.n, cfg.p
        self.plants = cfg.plants()
        self.team = TeamPlant(self.plants)
        self.state = self.team.initial(cfg.x0, cfg.xi0)
        self._last_v_r = np.zeros((n, p))
        self._clock_codec = wire.ClockCodec()
        self._odom = [wire.OdometryCodec(topics.WORLD_FRAME, f"agent_{i}") for i in range(1, n + 1)]
        self._vector = wire.vector3_stamped(topics.WORLD_FRAME)
        self._pad = (0.0,) * (3 - p)
        # N agents and the sensor follow /clock (BinformNode.follow_sim_clock).
        self._clock = self.publisher(Clock, topics.CLOCK, n + 1 + recorder)
        self._odom_pubs = [
            self.publisher(Odometry, topics.odom(i), 1 + recorder) for i in range(1, n + 1)
        ]
        self._y_pubs = [
            self.publisher(Vector3Stamped, topics.velocity_error(i), 1 + recorder)
            for i in range(1, n + 1)
        ]
        twist = wire.twist_stamped(topics.WORLD_FRAME)

        def picked(sec: int, nanosec: int, values: tuple[float, ...]) -> tuple[int, int, Any]:
            return sec, nanosec, values[:p]

        def decode(data: bytes) -> tuple[int, int, Any]:
            return picked(*twist.decode(data))

        zero = (0.0,) * p  # realtime: commands held at zero until an agent's first
        for i in range(1, n + 1):
            for msg_type, topic in (
                (TwistStamped, topics.cmd_vel(i)),
                (WrenchStamped, topics.force(i)),
            ):
                self.step_input(msg_type, topic, decode, finite_problem, zero, from_values=picked)
        # realtime: odometry and velocity errors every odom_every plant steps
        self.odom_every = int(self.parameter("odom_every", 1))
        self._announced: set[str] = set()
        self.control_subscription(
            String, topics.READY, lambda msg: self._announced.add(msg.data), READY_QOS
        )
        self._recorder_done = -1
        self._published = -1  # the last step published
        if self.recorded and self.realtime is None:  # realtime never waits for it
            self.control_subscription(UInt64, topics.RECORDED, self._on_recorded)
        self._started = self._last_report = self._paced_from = 0.0

    def _unseen_observers(self) -> list[str]:
        """The added nodes not yet on the ROS graph (each looked up until it is seen)."""
        if self._unseen:
            graph = self.node.get_node_names_and_namespaces()
            seen = {topics.fully_qualified(namespace, name) for name, namespace in graph}
            self._unseen = [name for name in self._unseen if name not in seen]
        return self._unseen

    def _awaited(self) -> str:
        """What step 0 still waits for (a start-up timeout names it)."""
        waits = []
        if not self.peers <= self._announced:
            missing = ", ".join(sorted(self.peers - self._announced))
            waits.append(f"nodes to announce themselves on /binform/ready: {missing}")
        if self._unseen:
            waits.append(f"added nodes to appear on the ROS graph: {', '.join(self._unseen)}")
        return "plant_sim: " + "; ".join(waits)

    def _on_recorded(self, msg: UInt64) -> None:
        self._recorder_done = int(msg.data) - 1  # last step fully recorded
        self._publish_if_due()

    def begin(self) -> None:
        """Wait until every expected node has announced itself and every added node is on
        the ROS graph, then publish step 0."""
        self.host.spin_until(
            lambda: self.peers <= self._announced and not self._unseen_observers(),
            self.startup_timeout,
            self._awaited,
        )
        if self.host.stopping:
            return
        self._started = self._last_report = self._paced_from = time.monotonic()
        report("started", steps=self.steps)
        if self.realtime is None:
            if self.pace > 0:  # a step not yet due is published by this timer
                self.timer(min(self.cfg.dt / self.pace, PACE_TICK_S), self._publish_if_due)
            self._publish_if_due()

    def _publish_if_due(self) -> None:
        """Publish step k once the last one is answered, the recorder is close enough and,
        paced, its wall time k dt / pace has come."""
        if self._published == self.k or self.k > self.steps or self._started == 0.0:
            return
        if self._recorder_behind():
            return  # the recorder's next report (_on_recorded) publishes it
        if self.pace > 0 and not self._paced_due():
            return
        self._publish_state()
        self._clock.publish(self._clock_codec.encode(*self.stamp))
        self._published = self.k

    def _recorder_behind(self) -> bool:
        """Flow control: step k waits until the recorder is within max_lead steps of it."""
        return self.recorded and self.k - self._recorder_done > self.max_lead

    def _paced_due(self) -> bool:
        """--pace: whether step k's wall time k dt / pace (from step 0) has come. A step more
        than a tick late moves the schedule instead of being caught up at full speed, so the
        run never goes faster than the pace over more than one tick (PACE_TICK_S)."""
        due = self._paced_from + self.k * self.cfg.dt / self.pace
        now = time.monotonic()
        if now < due:
            return False
        if now > due + PACE_TICK_S:
            self._paced_from += now - due
        return True

    def _publish_state(self) -> None:
        """Every agent's odometry and velocity error at the current stamp."""
        sec, nanosec = self.stamp
        pad = self._pad
        xi = self.state.xi
        # tolist: Python floats pack faster
        velocities, positions, ys = (
            (xi + self._last_v_r).tolist(),
            self.state.x.tolist(),
            xi.tolist(),
        )
        for i, (velocity, position, y) in enumerate(zip(velocities, positions, ys)):
            self._odom_pubs[i].send(
                self._odom[i].encode, sec, nanosec, (*position, *pad), (*velocity, *pad)
            )
            self._y_pubs[i].send(self._vector.encode, sec, nanosec, (*y, *pad))  # y = h(xi) = xi

    def on_step(self, values: list[Any]) -> None:
        """values: v^r_i and u_i of every agent; integrate over [t_k, t_k + dt)."""
        if self.k == self.steps:
            return  # the last commands are recorded, not integrated
        v_rs, us = np.array(values[0::2]), np.array(values[1::2])
        self.state = self.team.step(self.state, us, v_rs)
        self._last_v_r = v_rs

    def stepped(self) -> None:
        if self.realtime is not None:
            self._stepped_realtime()
            return
        now = time.monotonic()
        if self.k > self.steps:
            self._report_end(self.k, now)
            return
        if now - self._last_report >= PROGRESS_PERIOD_S:
            report("progress", done=self.k, total=self.steps + 1)
            self._last_report = now
        self._publish_if_due()

    def _stepped_realtime(self) -> None:
        """Realtime, after integrating to t_k (or at t = 0): the state and /clock every
        odom_every steps and at the end, progress lines for the launcher."""
        if self.k % self.odom_every == 0 or self.k >= self.steps:
            self._publish_state()
            self._clock.publish(self._clock_codec.encode(*self.stamp))
            self._published = self.k
        now = time.monotonic()
        if self.k >= self.steps:
            self._report_end(self.k + 1, now)
        elif now - self._last_report >= PROGRESS_PERIOD_S:
            report("progress", done=self.k, total=self.steps + 1)
            self._last_report = now

    def _report_end(self, done: int, now: float) -> None:
        """The last progress report, and the loop's wall time (run.json's plant_wall_s)."""
        report("progress", done=done, total=self.steps + 1)
        report("finished", done=done, wall_s=now - self._started)

    def progress(self) -> object:
        return super().progress(), self._recorder_done

    def stalls_count(self) -> bool:
        return self._started > 0.0

    def awaits(self) -> list[str]:
        """The recorder's progress (flow control), nothing (--pace), or the commands."""
        if self.realtime is not None:
            return self.realtime.awaits()
        if self._recorder_behind():
            return [topics.RECORDED]
        if self.pace > 0 and self._published != self.k:
            return []
        return super().awaits()

    def waiting_for(self) -> str:
        if self.realtime is not None:
            return self.realtime.waiting_for()
        if self._recorder_behind():
            return f"the recorder (at step {self._recorder_done}) to catch up with step {self.k}"
        if self.pace > 0 and self._published != self.k:
            return f"the wall time of step {self.k} (--pace {self.pace:g})"
        return "commands of " + super().waiting_for()

    def end(self) -> None:
        if self.host.stopping and self._started and not self.finished():
            self._report_end(self.k, time.monotonic())


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_node(PlantSimNode, argv))


if __name__ == "__main__":
    main()
