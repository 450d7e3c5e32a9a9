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
from std_msgs.msg import String

from binform_common import topics, wire
from binform_common.inputs import finite_problem
from binform_common.reports import report
from binform_common.ros.host import Host, run_node
from binform_common.ros.node import BinformNode
from binform_common.ros.qos import READY_QOS
from binform_sim.plant.config import from_parameters
from binform_sim.plant.dynamics import TeamPlant
from binform_sim.plant.schedule import (
    PROGRESS_PERIOD_S,
    SCHEDULES,
    LockstepSchedule,
    RealtimeSchedule,
)


class PlantSimNode(BinformNode):
    CLOCK_MASTER = True  # realtime: its timer makes simulation time and publishes /clock

    def __init__(self, host: Host, cli_args: list[str] | None = None) -> None:
        super().__init__(host, "plant_sim", cli_args)
        self.cfg = cfg = from_parameters(self.parameters())
        self.dt = cfg.dt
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
        self._announced: set[str] = set()
        self.control_subscription(
            String, topics.READY, lambda msg: self._announced.add(msg.data), READY_QOS
        )
        self._started = self._last_report = 0.0
        # when a step is published: chosen once, by the mode (binform_sim.plant.schedule)
        self.schedule: LockstepSchedule | RealtimeSchedule = SCHEDULES[self.mode](self)

    @property
    def started(self) -> bool:
        """Step 0 has begun."""
        return self._started > 0.0

    def _unseen_observers(self) -> list[str]:
        """The added nodes not yet on the ROS graph (each looked up until it is seen)."""
        if self._unseen:
            graph = self.node.get_node_names_and_namespaces()
            seen = {topics.fully_qualified(namespace, name) for name, namespace in graph}
            self._unseen = [name for name in self._unseen if name not in seen]
        return self._unseen

    def unready(self) -> str:
        """What step 0 still waits for: every expected node announced on /binform/ready,
        every added node on the ROS graph ('' once there; a start-up timeout names it)."""
        waits = []
        if not self.peers <= self._announced:
            missing = ", ".join(sorted(self.peers - self._announced))
            waits.append(f"nodes to announce themselves on /binform/ready: {missing}")
        if self._unseen_observers():
            waits.append(f"added nodes to appear on the ROS graph: {', '.join(self._unseen)}")
        return "plant_sim: " + "; ".join(waits) if waits else ""

    def begin(self) -> None:
        """Every node is ready (:meth:`unready`): step 0 (its schedule's)."""
        self._started = self._last_report = time.monotonic()
        report("started", steps=self.steps)
        self.schedule.begin()

    def publish_step(self) -> None:
        """Every agent's odometry and velocity error at the current stamp, and /clock."""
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
        self._clock.publish(self._clock_codec.encode(sec, nanosec))

    def on_step(self, values: list[Any]) -> None:
        """values: v^r_i and u_i of every agent; integrate over [t_k, t_k + dt)."""
        if self.k == self.steps:
            return  # the last commands are recorded, not integrated
        v_rs, us = np.array(values[0::2]), np.array(values[1::2])
        self.state = self.team.step(self.state, us, v_rs)
        self._last_v_r = v_rs

    def stepped(self) -> None:
        self.schedule.stepped()

    def report_progress(self, now: float) -> None:
        """A progress report every PROGRESS_PERIOD_S."""
        if now - self._last_report >= PROGRESS_PERIOD_S:
            report("progress", done=self.k, total=self.steps + 1)
            self._last_report = now

    def report_end(self, done: int, now: float) -> None:
        """The last progress report, and the loop's wall time (run.json's plant_wall_s)."""
        report("progress", done=done, total=self.steps + 1)
        report("finished", done=done, wall_s=now - self._started)

    def progress(self) -> object:
        return super().progress(), self.schedule.recorder_done

    def stalls_count(self) -> bool:
        return self.started

    def awaits(self) -> list[str]:
        return self.schedule.awaits()

    def waiting_for(self) -> str:
        return self.schedule.waiting_for()

    def end(self) -> None:
        if self.host.stopping and self.started and not self.finished():
            self.report_end(self.k, time.monotonic())


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_node(PlantSimNode, argv))


if __name__ == "__main__":
    main()
