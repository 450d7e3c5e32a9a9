"""The coarse sensor node: true poses in, one bit per edge and axis out.

Subscribes to every /agent_i/odom; once it holds all poses stamped t_k it publishes, for
every edge k, /edge_k/sign = sign(z_k - z_k*) (geometry_msgs/Vector3Stamped, components
exactly +1 or -1; components beyond p are 0). It is the only node that knows z*, and it
never publishes a magnitude.
"""

from __future__ import annotations

import sys

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry

from binform_common import topics, wire
from binform_common.lockstep import LockstepNode, RunError, run_node
from binform_common.stamps import stamp_of, step_ns, step_of
from binform_sensor.parameters import from_parameters
from binform_sensor.quantizer import edge_signs


class SensorNode(LockstepNode):
    def __init__(self, argv: list[str] | None = None) -> None:
        super().__init__("coarse_sensor", argv)
        self.cfg = from_parameters(self.parameters())
        recorder = 1 if self.parameter("recorded", False) else 0
        self.dt_ns = step_ns(self.cfg.dt)
        self._heads = [h - 1 for h in self.cfg.heads]
        self._tails = [t - 1 for t in self.cfg.tails]
        self._sign = wire.vector3_stamped(topics.WORLD_FRAME)
        self._odom = [wire.OdometryCodec(topics.WORLD_FRAME, f"agent_{i}")
                      for i in range(1, self.cfg.n + 1)]
        self._positions: dict[int, tuple[float, ...]] = {}
        self._pubs = [self.publisher(Vector3Stamped, topics.edge_sign(k), 2 + recorder)
                      for k in range(1, len(self.cfg.heads) + 1)]
        for i in range(1, self.cfg.n + 1):
            self.subscription(Odometry, topics.odom(i), lambda data, i=i: self._on_odom(i, data))
        self.follow_sim_clock()

    def _on_odom(self, agent: int, data: bytes) -> None:
        sec, nanosec, position = self._odom[agent - 1].decode_position(data)
        k = step_of(sec, nanosec, self.dt_ns)
        if k != self.k:
            raise RunError(f"coarse_sensor: {topics.odom(agent)} stamped step {k} while at "
                           f"step {self.k}: the lockstep protocol was broken")
        self._positions[agent] = position[:self.cfg.p]
        if len(self._positions) == self.cfg.n:
            self._publish_signs()

    def _publish_signs(self) -> None:
        x = np.array([self._positions[i] for i in range(1, self.cfg.n + 1)])
        signs = edge_signs(x, self._heads, self._tails, self.cfg.z_star)
        sec, nanosec = stamp_of(self.k, self.dt_ns)
        pad = (0.0,) * (3 - self.cfg.p)
        for pub, s in zip(self._pubs, signs):
            pub.publish(self._sign.encode(sec, nanosec, (*s, *pad)))
        self._positions = {}
        self.k += 1

    def waiting_for(self) -> str:
        missing = [topics.odom(i) for i in range(1, self.cfg.n + 1) if i not in self._positions]
        return f"step {self.k}: " + ", ".join(missing)


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_node(lambda: SensorNode(argv), lambda node: node.run_steps(node.waiting_for)))


if __name__ == "__main__":
    main()
