"""Topic names and types of a binform run. Agents and edges are 1-based, as in the paper."""

from __future__ import annotations

import re
from collections.abc import Iterable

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
    """Node names: plant_sim, coarse_sensor, agent_<i>, recorder (all in the run's namespace)."""
    return f"agent_{agent}" if role == "agent" else role


REALTIME_PREFIX = "/binform/realtime/"


def realtime_diagnostics(node: str) -> str:
    """A realtime node's timing and hold counts (binform_common.ros.realtime.DIAGNOSTICS)."""
    return f"{REALTIME_PREFIX}{node}"


# -- namespaces --------------------------------------------------------------------------
# A run's nodes and topics live in one ROS namespace: the root ("/", every name above) or
# e.g. "/team_a", where /agent_1/odom is /team_a/agent_1/odom and /clock is /team_a/clock
# (two lockstep runs on one domain each keep their own clock). The nodes name their topics
# relative to their namespace (binform_common.ros.transport), as ROS nodes do, so that
# ``--ros-args -r __ns:=/team_a`` moves a node with every topic it uses.
ROOT = "/"
_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def namespace_problem(namespace: str) -> str | None:
    """Why ``namespace`` is not a ROS namespace binform can run in (None: it is one):
    tokens of letters, digits and underscores, not starting with a digit, joined by '/'."""
    inner = namespace.strip("/")
    if inner == "":
        return None
    if (
        "//" in namespace
        or len(namespace) > 200
        or not all(_TOKEN.fullmatch(token) for token in inner.split("/"))
    ):
        return (
            f"namespace {namespace!r} is not a ROS namespace: give names of letters, digits "
            f"and underscores (not starting with a digit) joined by '/', e.g. team_a or lab/team_a"
        )
    return None


def full_namespace(namespace: str) -> str:
    """``"team_a"``, ``"/team_a/"`` -> ``"/team_a"``; ``""`` or ``"/"`` -> ``"/"``."""
    return "/" + namespace.strip("/")


def relative(name: str) -> str:
    """A run's topic (``/agent_1/odom``) as the name its nodes create (``agent_1/odom``),
    which ROS resolves in the node's namespace."""
    return name.lstrip("/")


def namespaced(namespace: str, name: str) -> str:
    """``/agent_1/odom`` in ``/team_a``: ``/team_a/agent_1/odom`` (the name on the graph)."""
    return full_namespace(namespace).rstrip("/") + name


def fully_qualified(namespace: str, node: str) -> str:
    """A node's fully qualified name: ``/team_a/agent_1``."""
    return namespaced(namespace, "/" + node)


def parameters_key(namespace: str, node: str) -> str:
    """The key of a node's block in its parameters file: its name in the root namespace
    (``agent_1:``), else its fully qualified name (``/team_a/agent_1:``), which rcl matches."""
    return node if full_namespace(namespace) == ROOT else fully_qualified(namespace, node)


def namespace_of(names: Iterable[str]) -> str | None:
    """The namespace of a run from the topic names of its bag (where its /binform/scenario
    is), or None if none of them is a run's scenario."""
    for name in names:
        if name == SCENARIO or name.endswith(SCENARIO):
            return full_namespace(name.removesuffix(SCENARIO))
    return None


def rooted(namespace: str, name: str) -> str:
    """The run's own name of a topic on the graph: ``/team_a/agent_1/odom`` in ``/team_a``
    is ``/agent_1/odom``; a name outside the namespace is returned as it is."""
    prefix = full_namespace(namespace).rstrip("/")
    return name.removeprefix(prefix) if name.startswith(prefix + "/") else name
