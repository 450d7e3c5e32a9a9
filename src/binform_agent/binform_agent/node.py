"""The agent node: agent i's controller as a thin rclpy shell.

Subscribes to its own edges' /edge_k/sign, its own /agent_i/velocity_error and /clock (the
node's ROS clock follows it), and to nothing else. Once it holds every input stamped t_k it
publishes /agent_i/cmd_vel (v^r_i), /agent_i/force (u_i) and /agent_i/controller_state,
then advances its controller (binform_agent.controller).
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
from geometry_msgs.msg import TwistStamped, Vector3Stamped, WrenchStamped
from std_msgs.msg import Float64MultiArray

from binform_agent.controller import AgentController
from binform_agent.parameters import from_parameters
from binform_common import topics, wire
from binform_common.inputs import finite_problem, held_signs
from binform_common.ros.errors import RunError
from binform_common.ros.host import Host, run_node
from binform_common.ros.node import BinformNode


class AgentNode(BinformNode):
    def __init__(self, host: Host, cli_args: list[str] | None = None) -> None:
        super().__init__(host, "agent", cli_args)
        cfg = from_parameters(self.parameters())
        self.controller = AgentController(cfg)
        self.state = self.controller.initial_state()
        self.p = p = cfg.p
        recorder = 1 if self.parameter("recorded", False) else 0
        i = cfg.index
        vector = wire.vector3_stamped(topics.WORLD_FRAME)
        self._twist = wire.twist_stamped(topics.WORLD_FRAME)
        self._pad = (0.0,) * (3 - p) + (0.0, 0.0, 0.0)  # unused axes, then angular/torque
        self._cmd = self.publisher(TwistStamped, topics.cmd_vel(i), 1 + recorder)
        self._force = self.publisher(WrenchStamped, topics.force(i), 1 + recorder)
        labels, sizes = zip(*cfg.state_layout()) if cfg.state_layout() else ((), ())
        self._follower = cfg.is_follower
        self._state_codec = (
            wire.Float64ArrayCodec([*labels, "stamp"], [*sizes, 1]) if labels else None
        )
        self._state = (
            self.publisher(Float64MultiArray, topics.controller_state(i), recorder)
            if labels
            else None
        )

        def picked(sec: int, nanosec: int, values: tuple[float, ...]) -> tuple[int, int, Any]:
            """A Vector3Stamped, from its codec's values or its bytes: the p axes in use."""
            return sec, nanosec, values[:p]

        def decode(data: bytes) -> tuple[int, int, Any]:
            return picked(*vector.decode(data))

        for position, edge in enumerate(cfg.edges):
            check = cfg.sign_alphabet(position).check()
            self.step_input(
                Vector3Stamped, topics.edge_sign(edge), decode, check, from_values=picked
            )
        # Edges whose sensing model may deliver nothing at a step: hold the last value.
        self._holds = any(cfg.sign_alphabet(e).hold for e in range(len(cfg.edges)))
        self._held_signs: Any = None
        self.step_input(
            Vector3Stamped, topics.velocity_error(i), decode, finite_problem, from_values=picked
        )
        self.follow_sim_clock()

    def on_step(self, values: list[Any]) -> None:
        """values: the signs of each own edge, then y_k."""
        signs, y = np.array(values[:-1]), np.array(values[-1])
        if self._holds:
            try:
                signs = self._held_signs = held_signs(self._held_signs, signs)
            except ValueError as exc:
                raise RunError(f"{self.name}: step {self.k}: {exc}") from None
        cmd = self.controller.command(self.state, signs)
        sec, nanosec = self.stamp
        # (Python floats from tolist pack faster than numpy's, and are the same doubles)
        self._cmd.send(self._twist.encode, sec, nanosec, (*cmd.v_r.tolist(), *self._pad))
        self._force.send(self._twist.encode, sec, nanosec, (*cmd.u.tolist(), *self._pad))
        if self._state is not None and self._state_codec is not None:
            parts = self.state.labelled(self._follower).values()
            self._state.publish(
                self._state_codec.encode(
                    (*np.concatenate(list(parts)).tolist(), sec + nanosec * 1e-9)
                )
            )
        self.state = self.controller.advance(self.state, y, cmd)


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_node(AgentNode, argv))


if __name__ == "__main__":
    main()
