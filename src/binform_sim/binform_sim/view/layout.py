"""The Foxglove layout of a run, ROS-free: a 3D panel of the formation (the view's scene and
every agent's odometry) and plots of the formation error, edge 1's signs and agent 1's
force, as in the paper's Fig. 2, for a team of any size in any namespace.

config/foxglove/binform_layout.json is :func:`foxglove_layout` of paper run A (five agents,
the root namespace; a unit test holds the two equal); a recorded run writes its own
(DIR/foxglove_layout.json), whose topics are the run's.
"""

from __future__ import annotations

from typing import Any

from binform_common import topics
from binform_sim.view.config import ERROR_TOPIC, SCENE_TOPIC

LAYOUT_FILE = "foxglove_layout.json"  # in a run's directory
_COLORS = {
    "error": "#1f77b4",
    "norm": "#ff7f0e",
    "x": "#2ca02c",
    "sign_x": "#d62728",
    "sign_y": "#9467bd",
    "force_y": "#8c564b",
}
_PLOT = {
    "showXAxisLabels": True,
    "showYAxisLabels": True,
    "showLegend": True,
    "legendDisplay": "floating",
    "showPlotValuesInLegend": True,
    "isSynced": True,
    "xAxisVal": "timestamp",
    "sidebarDimension": 240,
}


def _path(value: str, label: str, color: str) -> dict[str, Any]:
    return {
        "value": value,
        "enabled": True,
        "timestampMethod": "receiveTime",
        "label": label,
        "color": color,
    }


def _three_d(visible: list[str]) -> dict[str, Any]:
    zeros = [0, 0, 0]
    return {
        "cameraState": {
            "distance": 14,
            "perspective": False,
            "phi": 0,
            "thetaOffset": 0,
            "target": zeros,
            "targetOffset": zeros,
            "targetOrientation": [0, 0, 0, 1],
            "fovy": 45,
            "near": 0.01,
            "far": 5000,
        },
        "followMode": "follow-none",
        "followTf": topics.WORLD_FRAME,
        "scene": {"enableStats": False, "transforms": {"showLabel": False}},
        "transforms": {},
        "topics": {topic: {"visible": True} for topic in visible},
        "layers": {
            "grid": {
                "visible": True,
                "layerId": "foxglove.Grid",
                "frameId": topics.WORLD_FRAME,
                "size": 20,
                "divisions": 20,
                "lineWidth": 1,
                "color": "#248eff40",
                "position": zeros,
                "rotation": zeros,
                "order": 1,
            }
        },
    }


def foxglove_layout(agents: int, namespace: str = topics.ROOT) -> dict[str, Any]:
    """The layout of a run of ``agents`` agents in ``namespace`` (its topics' names)."""

    def named(topic: str) -> str:
        return topics.namespaced(namespace, topic)

    error, sign, force = named(ERROR_TOPIC), named(topics.edge_sign(1)), named(topics.force(1))
    odometry = [named(topics.odom(i)) for i in range(1, agents + 1)]
    c = _COLORS
    return {
        "configById": {
            "3D!binform_formation": _three_d([named(SCENE_TOPIC), *odometry]),
            "Plot!binform_error": {
                "title": "formation error |z~| (live view; binform bag play --view)",
                "paths": [
                    _path(f"{error}.error", "max_k |z~_k|", c["error"]),
                    _path(f"{error}.z_tilde_norm[0]", "|z~_1|", c["norm"]),
                    _path(f"{error}.z_tilde[0].x", "z~_1,x", c["x"]),
                ],
                **_PLOT,
            },
            "Plot!binform_sign": {
                "title": f"sign z~_1 (edge 1, {sign})",
                "paths": [
                    _path(f"{sign}.vector.x", "sign z~_1,x", c["sign_x"]),
                    _path(f"{sign}.vector.y", "sign z~_1,y", c["sign_y"]),
                ],
                **_PLOT,
            },
            "Plot!binform_force": {
                "title": f"u_1 (agent 1's force input, {force})",
                "paths": [
                    _path(f"{force}.wrench.force.x", "u_1,x", c["x"]),
                    _path(f"{force}.wrench.force.y", "u_1,y", c["force_y"]),
                ],
                **_PLOT,
            },
        },
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": {
            "direction": "row",
            "first": "3D!binform_formation",
            "second": {
                "direction": "column",
                "first": "Plot!binform_error",
                "second": {
                    "direction": "column",
                    "first": "Plot!binform_sign",
                    "second": "Plot!binform_force",
                },
                "splitPercentage": 34,
            },
            "splitPercentage": 55,
        },
    }
