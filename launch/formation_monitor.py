#!/usr/bin/env python3
"""A node of your own next to a run: prints the formation error once a second.

An ordinary rclpy node (nothing of binform's): it subscribes to every /agent_i/odom and
prints ``t = <sim time> s  |z~| = <norm of z - z*>`` once a wall-clock second. Its
parameters (n, the edges' heads and tails, z* row-major) come from the parameters file the
launch script writes for it (``--ros-args --params-file``). Best-effort subscriptions: it
never holds the run back. Exits 0 on Ctrl-C / SIGINT (how the launcher stops it).
"""

from __future__ import annotations

import signal
import sys
import time

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data


class FormationMonitor(Node):
    def __init__(self) -> None:
        super().__init__("formation_monitor", automatically_declare_parameters_from_overrides=True)
        get = lambda name: self.get_parameter(name).value  # noqa: E731
        n, p = int(get("n")), int(get("p"))
        self.heads = np.array(get("heads")) - 1
        self.tails = np.array(get("tails")) - 1
        self.z_star = np.array(get("z_star"), dtype=float).reshape(len(self.heads), p)
        self.x = np.full((n, p), np.nan)
        self.stamp = 0.0
        self.printed = 0.0
        for i in range(n):
            self.create_subscription(
                Odometry, f"/agent_{i + 1}/odom", self.receiver(i, p), qos_profile_sensor_data
            )

    def receiver(self, i: int, p: int):
        def receive(msg: Odometry) -> None:
            position = msg.pose.pose.position
            self.x[i] = (position.x, position.y, position.z)[:p]
            self.stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            if time.monotonic() - self.printed >= 1.0 and not np.isnan(self.x).any():
                error = self.x[self.heads] - self.x[self.tails] - self.z_star
                print(f"t = {self.stamp:.3f} s  |z~| = {np.linalg.norm(error):.6f}", flush=True)
                self.printed = time.monotonic()

        return receive


def main() -> int:
    rclpy.init(args=sys.argv)
    node = FormationMonitor()
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(True))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(True))
    while not stop and rclpy.ok():
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
