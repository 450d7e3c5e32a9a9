"""The coarse sensor node: true poses in, one bit per edge and axis out.

Subscribes to every /agent_i/odom; once it holds all poses stamped t_k it publishes, for
every edge k, /edge_k/sign = sign(z_k - z_k*) (geometry_msgs/Vector3Stamped, components
exactly +1 or -1; components beyond p are 0). It is the only node of the loop that knows z*,
and it never publishes a magnitude. With a scenario's ``sensing:`` section each edge's value
comes from its model (binform_sensor.models): 0 from a dead zone, and where the model
delivers nothing at a step, the hold marker (NaN on every axis in use), so that the agents
still know that step k is complete; at the end it logs every edge's samples sent and
delivered.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry

from binform_common import topics, wire
from binform_common.inputs import finite_problem
from binform_common.ros.host import Host, run_node
from binform_common.ros.node import BinformNode
from binform_sensor.models import Sensing, sensed
from binform_sensor.parameters import from_parameters
from binform_sensor.quantizer import edge_errors


class SensorNode(BinformNode):
    def __init__(self, host: Host, cli_args: list[str] | None = None) -> None:
        super().__init__(host, "coarse_sensor", cli_args)
        self.cfg = cfg = from_parameters(self.parameters())
        recorder = 1 if self.parameter("recorded", False) else 0
        self._heads, self._tails = cfg.ends
        self._sign = wire.vector3_stamped(topics.WORLD_FRAME)
        self._pad = (0.0,) * (3 - cfg.p)
        self._pubs = [
            self.publisher(Vector3Stamped, topics.edge_sign(k), 2 + recorder)
            for k in range(1, len(cfg.heads) + 1)
        ]
        p = cfg.p
        for i in range(1, cfg.n + 1):
            odom = wire.OdometryCodec(topics.WORLD_FRAME, f"agent_{i}")

            def decode(data: bytes, odom: wire.OdometryCodec = odom) -> tuple[int, int, Any]:
                sec, nanosec, position = odom.decode_position(data)
                return sec, nanosec, position[:p]

            def picked(
                sec: int, nanosec: int, position: tuple[float, ...], velocity: tuple[float, ...]
            ) -> tuple[int, int, Any]:  # the plant's odometry as values (OdometryCodec.encode)
                return sec, nanosec, position[:p]

            self.step_input(Odometry, topics.odom(i), decode, finite_problem, from_values=picked)
        self.follow_sim_clock()
        self._sensing = Sensing(cfg.sensing) if cfg.sensing is not None else None

    def on_step(self, values: list[Any]) -> None:
        """values: x_i(t_k) of every agent."""
        positions = np.array(values)
        z_error = edge_errors(positions, self._heads, self._tails, self.cfg.z_star)
        signs = sensed(self._sensing, z_error)
        sec, nanosec = self.stamp
        for pub, s in zip(self._pubs, signs.tolist()):  # Python floats pack faster
            pub.send(self._sign.encode, sec, nanosec, (*s, *self._pad))

    def end(self) -> None:
        if self._sensing is not None:
            counts = ", ".join(
                f"edge_{k} {sent}/{received}"
                for k, (sent, received) in enumerate(self._sensing.counts(), start=1)
            )
            self.log.info(f"samples sent/delivered per edge after step {self.k - 1}: {counts}")


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_node(SensorNode, argv))


if __name__ == "__main__":
    main()
