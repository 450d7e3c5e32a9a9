"""The plant simulator node: drives the lockstep loop and publishes the simulation clock.

Step k: publish every /agent_i/odom (pose x_i, twist x_i' over the last step), every
/agent_i/velocity_error (y_i = xi_i) and /clock = t_k; wait for every agent's
/agent_i/cmd_vel and /agent_i/force stamped t_k; integrate each plant over
[t_k, t_k + dt) with them held (binform_sim.plant). Before step 0 it waits until every
expected node has announced itself on /binform/ready, and it never runs more than
``max_lead`` steps ahead of the recorder. It prints ``progress K_DONE K`` lines on stdout
for the launcher.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from geometry_msgs.msg import TwistStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String, UInt64

from binform_common import topics, wire
from binform_common.lockstep import LATCHED_QOS, LockstepNode, RunError, run_node
from binform_common.stamps import stamp_of, step_ns, step_of
from binform_sim.plant_parameters import from_parameters

RECORDED_TOPIC = "/binform/recorded"
PROGRESS_PERIOD_S = 0.25


class PlantSimNode(LockstepNode):
    def __init__(self, argv: list[str] | None = None) -> None:
        super().__init__("plant_sim", argv)
        self.cfg = from_parameters(self.parameters())
        self.max_lead = int(self.parameter("max_lead", 200))
        self.peers = set(self.parameter("peers"))
        self.recorded = bool(self.parameter("recorded", False))
        recorder = 1 if self.recorded else 0
        self.dt_ns = step_ns(self.cfg.dt)
        n = self.cfg.n
        self.plants = self.cfg.plants()
        self.states = [pl.initial_state(self.cfg.x0[i], self.cfg.xi0[i])
                       for i, pl in enumerate(self.plants)]
        self._last_v_r = [np.zeros(self.cfg.p) for _ in range(n)]
        self._clock_codec = wire.ClockCodec()
        self._odom = [wire.OdometryCodec(topics.WORLD_FRAME, f"agent_{i}")
                      for i in range(1, n + 1)]
        self._vector = wire.vector3_stamped(topics.WORLD_FRAME)
        self._twist = wire.twist_stamped(topics.WORLD_FRAME)
        # N agents and the sensor follow /clock (LockstepNode.follow_sim_clock).
        self._clock = self.publisher(Clock, topics.CLOCK, n + 1 + recorder)
        self._odom_pubs = [self.publisher(Odometry, topics.odom(i), 1 + recorder)
                           for i in range(1, n + 1)]
        self._y_pubs = [self.publisher(Vector3Stamped, topics.velocity_error(i), 1 + recorder)
                        for i in range(1, n + 1)]
        self._v_r: dict[int, tuple[float, ...]] = {}
        self._u: dict[int, tuple[float, ...]] = {}
        for i in range(1, n + 1):
            self.subscription(TwistStamped, topics.cmd_vel(i),
                              lambda data, i=i: self._on_command(self._v_r, i, data))
            self.subscription(WrenchStamped, topics.force(i),
                              lambda data, i=i: self._on_command(self._u, i, data))
        self._announced: set[str] = set()
        self.node.create_subscription(String, topics.READY, self.notifying(
            lambda msg: self._announced.add(msg.data)), LATCHED_QOS)
        self._recorder_done = -1
        if self.recorded:
            self.node.create_subscription(UInt64, RECORDED_TOPIC,
                                          self.notifying(self._on_recorded), LATCHED_QOS)
        scenario = self.parameter("scenario_yaml", "")
        self._scenario_pub = self.node.create_publisher(String, topics.SCENARIO, LATCHED_QOS)
        self._scenario_pub.publish(String(data=scenario))

    def _on_recorded(self, msg: UInt64) -> None:
        self._recorder_done = int(msg.data) - 1  # last step fully recorded

    def _on_command(self, store: dict[int, tuple[float, ...]], agent: int, data: bytes) -> None:
        sec, nanosec, values = self._twist.decode(data)
        k = step_of(sec, nanosec, self.dt_ns)
        if k != self.k:
            raise RunError(f"plant_sim: a command of agent_{agent} is stamped step {k} while "
                           f"at step {self.k}: the lockstep protocol was broken")
        store[agent] = values[:self.cfg.p]

    def _commands_complete(self) -> bool:
        return len(self._u) == self.cfg.n and len(self._v_r) == self.cfg.n

    def _missing_commands(self) -> str:
        missing = []
        for i in range(1, self.cfg.n + 1):
            absent = [name for name, got in (("cmd_vel", self._v_r), ("force", self._u))
                      if i not in got]
            if absent:
                missing.append(f"agent_{i} ({', '.join(absent)})")
        return f"commands of step {self.k} from " + ", ".join(missing)

    def _publish_step(self) -> None:
        sec, nanosec = stamp_of(self.k, self.dt_ns)
        pad = (0.0,) * (3 - self.cfg.p)
        for i, state in enumerate(self.states):
            velocity = state.xi + self._last_v_r[i]
            self._odom_pubs[i].publish(self._odom[i].encode(sec, nanosec, (*state.x, *pad),
                                                            (*velocity, *pad)))
            y = self.plants[i].model.h(state.xi)
            self._y_pubs[i].publish(self._vector.encode(sec, nanosec, (*y, *pad)))
        self._clock.publish(self._clock_codec.encode(sec, nanosec))

    def _integrate(self) -> None:
        for i in range(self.cfg.n):
            u, v_r = np.array(self._u[i + 1]), np.array(self._v_r[i + 1])
            self.states[i] = self.plants[i].step(self.states[i], u, v_r)
            self._last_v_r[i] = v_r
        self._u, self._v_r = {}, {}

    def run(self) -> None:
        self.wait_for_peers()
        self.spin_until(lambda: self.peers <= self._announced,
                        float(self.parameter("startup_timeout_s", 60.0)),
                        lambda: "nodes to announce themselves on /binform/ready: "
                        + ", ".join(sorted(self.peers - self._announced)))
        started = last_report = time.monotonic()
        print(f"started {self.steps}", flush=True)
        while self.k <= self.steps and not self.stopping:
            if self.recorded and self.k - self._recorder_done > self.max_lead:
                self.spin_until(lambda: self.k - self._recorder_done <= self.max_lead,
                                self.timeout, lambda: f"the recorder (at step "
                                f"{self._recorder_done}) to catch up with step {self.k}",
                                progress=lambda: self._recorder_done,
                                stalls_count=lambda: True)
            self._publish_step()
            self.spin_until(self._commands_complete, self.timeout, self._missing_commands,
                            progress=lambda: len(self._u) + len(self._v_r),
                            stalls_count=lambda: True)
            if self.stopping:
                break
            if self.k < self.steps:
                self._integrate()
            self.k += 1
            now = time.monotonic()
            if now - last_report >= PROGRESS_PERIOD_S:
                print(f"progress {self.k} {self.steps + 1}", flush=True)
                last_report = now
        wall = time.monotonic() - started
        print(f"progress {self.k} {self.steps + 1}", flush=True)
        print(f"finished {self.k} {wall:.6f}", flush=True)


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_node(lambda: PlantSimNode(argv), lambda node: node.run()))


if __name__ == "__main__":
    main()
