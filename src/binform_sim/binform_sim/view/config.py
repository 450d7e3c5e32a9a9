"""The view node's parameters and command line, ROS-free.

:func:`view_parameters` is what a launcher writes into the view's ``ros__parameters`` file
(as ``binform_sim.run.plan.node_parameters`` does for the nodes of the loop), and
:func:`view_command` the process that serves it. The view is outside the lockstep: no node
waits for it, it is not a plant peer, and it is stopped (SIGINT) after the run.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from binform_common import topics as run_topics
from binform_common.codec import INT, STR, List, Matrix, Record, Scalar
from binform_common.parameters import Array, Flat
from binform_sensor.quantizer import Ends0, edge_ends
from binform_sim.scenario.model import Scenario

NODE_NAME = "view"
MODULE = "binform_sim.view.node"
DEFAULT_PORT = 8765
DEFAULT_HOST = "127.0.0.1"
DEFAULT_RATE_HZ = 20.0
MAX_RATE_HZ = 200.0
SCENE_TOPIC = "/binform/view/scene"  # foxglove.SceneUpdate (protobuf)
ERROR_TOPIC = "/binform/view/formation_error"  # JSON: t, error, z_tilde_norm[k], z_tilde[k]
READY_LINE = "serving ws://"  # what the node prints once its server listens
# The formation-error channel's messages (JSON): the plots of config/foxglove name these.
ERROR_SCHEMA_NAME = "binform.FormationError"
ERROR_SCHEMA: dict[str, Any] = {
    "title": "binform formation error",
    "type": "object",
    "properties": {
        "t": {"type": "number", "description": "simulation time (s)"},
        "error": {"type": "number", "description": "max_k |z~_k|"},
        "z_tilde_norm": {"type": "array", "items": {"type": "number"}},
        "z_tilde": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {c: {"type": "number"} for c in "xyz"},
            },
        },
    },
}


@dataclass(frozen=True)
class ViewConfig:
    port: int
    host: str
    display_rate_hz: float
    topics: tuple[str, ...]
    types: tuple[str, ...]
    n: int
    heads: tuple[int, ...]  # 1-based agents; edge k = (heads[k-1], tails[k-1])
    tails: tuple[int, ...]
    z_star: Array  # (M, p)
    wait_for_start: bool = False  # subscribe to nothing until SIGUSR1 (the run has started)
    namespace: str = run_topics.ROOT  # the run's (its topics, the scene's, the view node's)

    @property
    def p(self) -> int:
        return int(self.z_star.shape[1])

    @property
    def edges(self) -> list[tuple[int, int]]:
        return list(zip(self.heads, self.tails))

    @property
    def ends(self) -> tuple[Ends0, Ends0]:
        """The edges' heads and tails as 0-based index arrays."""
        return edge_ends(self.heads, self.tails)

    def named(self, topic: str) -> str:
        """A run's topic (or the view's scene/error channel) in the run's namespace."""
        return run_topics.namespaced(self.namespace, topic)


def view_parameters(
    scenario: Scenario,
    topics: Sequence[tuple[str, str]],
    port: int = DEFAULT_PORT,
    host: str = DEFAULT_HOST,
    display_rate_hz: float = DEFAULT_RATE_HZ,
    wait_for_start: bool = False,
    namespace: str = run_topics.ROOT,
) -> Flat:
    """The view's parameters: where it serves, how often, which (topic, type) it forwards
    (the names on the graph: e.g. ``run.plan.step_topics`` in the run's ``namespace``),
    what the scene needs (N, the edges and z*), and whether it waits for SIGUSR1 before it
    subscribes to anything (a launcher that starts it next to nodes still in their start-up
    barrier)."""
    cfg = ViewConfig(
        port=int(port),
        host=host,
        display_rate_hz=float(display_rate_hz),
        topics=tuple(t for t, _ in topics),
        types=tuple(t for _, t in topics),
        n=scenario.n,
        heads=tuple(h for h, _ in scenario.edges),
        tails=tuple(t for _, t in scenario.edges),
        z_star=scenario.z_star,
        wait_for_start=bool(wait_for_start),
        namespace=run_topics.full_namespace(namespace),
    )
    out = CODEC.to_parameters(cfg)
    from_parameters(out)  # refuse now what the node would refuse later
    return out


def _view(**fields: Any) -> ViewConfig:
    fields["z_star"] = np.atleast_2d(fields["z_star"])
    fields["namespace"] = run_topics.full_namespace(fields["namespace"])
    return ViewConfig(**fields)


def _problem(cfg: ViewConfig) -> str | None:
    """What the scene cannot show, naming the parameters."""
    if len(cfg.topics) != len(cfg.types):
        return (
            f"view parameters 'topics' ({len(cfg.topics)}) and 'types' ({len(cfg.types)}) "
            "must be of the same length: one type per topic"
        )
    m = cfg.z_star.shape[0]
    if not len(cfg.heads) == len(cfg.tails) == m:
        return (
            f"view parameters 'heads' ({len(cfg.heads)}), 'tails' ({len(cfg.tails)}) and "
            f"'z_star' ({m} rows) must have one entry per edge"
        )
    bad = [a for a in cfg.heads + cfg.tails if not 1 <= a <= cfg.n]
    if bad:
        return f"view parameters 'heads'/'tails' name agent {bad[0]}: use 1..{cfg.n}"
    if not 1 <= cfg.z_star.shape[1] <= 3:
        return f"view parameter 'z_star' has {cfg.z_star.shape[1]} columns: use 1..3"
    return None


CODEC = Record(
    _view,
    {
        "port": (
            "port",
            Scalar(int, lambda v: None if 0 <= v <= 65535 else "give 0..65535 (0: any free)"),
        ),
        "host": ("host", Scalar(str, default=DEFAULT_HOST)),
        "display_rate_hz": (
            "display_rate_hz",
            Scalar(
                float,
                lambda v: None if 0 < v <= MAX_RATE_HZ else f"give a rate in (0, {MAX_RATE_HZ:g}]",
            ),
        ),
        "topics": ("topics", List(STR)),
        "types": ("types", List(STR)),
        "n": (
            "agents",
            Scalar(int, lambda v: None if v >= 1 else "give the number of agents, >= 1"),
        ),
        "heads": ("heads", List(INT)),
        "tails": ("tails", List(INT)),
        "z_star": ("z_star", Matrix()),
        "wait_for_start": ("wait_for_start", Scalar(bool, default=False)),
        "namespace": (
            "namespace",
            Scalar(str, run_topics.namespace_problem, default=run_topics.ROOT),
        ),
    },
    check=_problem,
)


def from_parameters(params: Flat) -> ViewConfig:
    """The view's configuration; ParameterError naming the parameter and the fix."""
    return CODEC.from_parameters(params)


def view_command(params_file: Path, namespace: str = run_topics.ROOT) -> list[str]:
    """The view node as its own process (``python -m binform_sim.view.node``), in the run's
    namespace."""
    return [
        sys.executable,
        "-m",
        MODULE,
        "--ros-args",
        "-r",
        f"__node:={NODE_NAME}",
        "-r",
        f"__ns:={run_topics.full_namespace(namespace)}",
        "--params-file",
        str(params_file),
    ]
