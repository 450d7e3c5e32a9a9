"""The agent node: agent i's controller as a thin rclpy shell.

Subscribes to its own edges' /edge_k/sign, its own /agent_i/velocity_error and (through
use_sim_time) /clock, and to nothing else. Once it holds every input stamped t_k it
publishes /agent_i/cmd_vel (v^r_i), /agent_i/force (u_i) and /agent_i/controller_state,
then advances its controller (binform_agent.controller).
"""

from __future__ import annotations

import sys

import numpy as np
from geometry_msgs.msg import TwistStamped, Vector3Stamped, WrenchStamped
from std_msgs.msg import Float64MultiArray

from binform_agent.controller import AgentController, AgentState
from binform_agent.parameters import from_parameters
from binform_common import topics, wire
from binform_common.lockstep import LockstepNode, RunError, run_node
from binform_common.stamps import stamp_of, step_ns, step_of


def state_layout(state: AgentState) -> tuple[list[str], list[int]]:
    """Labels and sizes of /agent_i/controller_state: the states agent i has, then the stamp
    t_k in seconds (last, so that a reader finds it in the final 8 bytes)."""
    parts = [(name, getattr(state, name)) for name in ("eta", "theta", "xi_hat")]
    present = [(name, value.shape[0]) for name, value in parts if value is not None]
    return [n for n, _ in present] + ["stamp"], [s for _, s in present] + [1]


class AgentNode(LockstepNode):
    def __init__(self, argv: list[str] | None = None) -> None:
        super().__init__("agent", argv)
        cfg = from_parameters(self.parameters())
        self.controller = AgentController(cfg)
        self.state = self.controller.initial_state()
        self.p = cfg.p
        recorder = 1 if self.parameter("recorded", False) else 0
        self.dt_ns = step_ns(cfg.dt)
        i = cfg.index
        self._vector = wire.vector3_stamped(topics.WORLD_FRAME)
        self._twist = wire.twist_stamped(topics.WORLD_FRAME)
        self._cmd = self.publisher(TwistStamped, topics.cmd_vel(i), 1 + recorder)
        self._force = self.publisher(WrenchStamped, topics.force(i), 1 + recorder)
        labels, sizes = state_layout(self.state)
        self._state_codec = wire.Float64ArrayCodec(labels, sizes) if len(labels) > 1 else None
        self._state = (self.publisher(Float64MultiArray, topics.controller_state(i), recorder)
                       if self._state_codec else None)
        self._edges = cfg.edges
        self._signs: dict[int, tuple[float, ...]] = {}
        self._y: tuple[float, ...] | None = None
        for edge in cfg.edges:
            self.subscription(Vector3Stamped, topics.edge_sign(edge),
                              lambda data, e=edge: self._on_sign(e, data))
        self.subscription(Vector3Stamped, topics.velocity_error(i), self._on_velocity_error)
        self.follow_sim_clock()

    def _check_stamp(self, sec: int, nanosec: int, topic: str) -> None:
        k = step_of(sec, nanosec, self.dt_ns)
        if k != self.k:
            raise RunError(f"{self.node.get_name()}: {topic} stamped step {k} while at step "
                           f"{self.k}: the lockstep protocol was broken")

    def _on_sign(self, edge: int, data: bytes) -> None:
        sec, nanosec, values = self._vector.decode(data)
        self._check_stamp(sec, nanosec, topics.edge_sign(edge))
        self._signs[edge] = values[:self.p]
        self._try_step()

    def _on_velocity_error(self, data: bytes) -> None:
        sec, nanosec, values = self._vector.decode(data)
        self._check_stamp(sec, nanosec, "velocity_error")
        self._y = values[:self.p]
        self._try_step()

    def _try_step(self) -> None:
        if self._y is None or len(self._signs) < len(self._edges):
            return
        signs = np.array([self._signs[e] for e in self._edges])
        y = np.array(self._y)
        cmd = self.controller.command(self.state, signs)
        sec, nanosec = stamp_of(self.k, self.dt_ns)
        pad = (0.0,) * (3 - self.p)
        self._cmd.publish(self._twist.encode(sec, nanosec, (*cmd.v_r, *pad, 0.0, 0.0, 0.0)))
        self._force.publish(self._twist.encode(sec, nanosec, (*cmd.u, *pad, 0.0, 0.0, 0.0)))
        if self._state is not None and self._state_codec is not None:
            parts = [v for v in (self.state.eta, self.state.theta, self.state.xi_hat)
                     if v is not None]
            self._state.publish(self._state_codec.encode(
                (*np.concatenate(parts), sec + nanosec * 1e-9)))
        self.state = self.controller.advance(self.state, y, cmd)
        self._signs, self._y = {}, None
        self.k += 1

    def waiting_for(self) -> str:
        missing = [topics.edge_sign(e) for e in self._edges if e not in self._signs]
        if self._y is None:
            missing.append(f"/agent_{self.controller.config.index}/velocity_error")
        return f"step {self.k}: " + ", ".join(missing)


def main(argv: list[str] | None = None) -> None:
    sys.exit(run_node(lambda: AgentNode(argv), lambda node: node.run_steps(node.waiting_for)))


if __name__ == "__main__":
    main()
