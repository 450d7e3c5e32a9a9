"""Topic names and types of a binform run. Agents and edges are 1-based, as in the paper."""

from __future__ import annotations

CLOCK = "/clock"
SCENARIO = "/binform/scenario"
READY = "/binform/ready"
RECORDED = "/binform/recorded"  # recorder -> plant sim: steps recorded on every topic

CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
ODOM_TYPE = "nav_msgs/msg/Odometry"
VECTOR_TYPE = "geometry_msgs/msg/Vector3Stamped"
TWIST_TYPE = "geometry_msgs/msg/TwistStamped"
WRENCH_TYPE = "geometry_msgs/msg/WrenchStamped"
ARRAY_TYPE = "std_msgs/msg/Float64MultiArray"
STRING_TYPE = "std_msgs/msg/String"
WORLD_FRAME = "world"


def odom(agent: int) -> str:
    """True pose and velocity of agent i (plant sim -> sensor)."""
    return f"/agent_{agent}/odom"


def velocity_error(agent: int) -> str:
    """Agent i's onboard measurement y_i = h_i(xi_i) (plant sim -> agent i)."""
    return f"/agent_{agent}/velocity_error"


def cmd_vel(agent: int) -> str:
    """Agent i's velocity reference v^r_i (agent i -> plant sim)."""
    return f"/agent_{agent}/cmd_vel"


def force(agent: int) -> str:
    """Agent i's force input u_i (agent i -> plant sim)."""
    return f"/agent_{agent}/force"


def controller_state(agent: int) -> str:
    """Agent i's internal-model and observer states (diagnostic)."""
    return f"/agent_{agent}/controller_state"


def edge_sign(edge: int) -> str:
    """sign(z_k - z_k*) of edge k (sensor -> the edge's two agents)."""
    return f"/edge_{edge}/sign"


def node_name(role: str, agent: int | None = None) -> str:
    """Node names: plant_sim, coarse_sensor, agent_<i>, recorder (all in the root namespace)."""
    return f"agent_{agent}" if role == "agent" else role


REALTIME_PREFIX = "/binform/realtime/"


def realtime_diagnostics(node: str) -> str:
    """A realtime node's timing and hold counts (binform_common.ros.realtime.DIAGNOSTICS)."""
    return f"{REALTIME_PREFIX}{node}"
