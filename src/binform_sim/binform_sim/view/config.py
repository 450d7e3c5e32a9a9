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
from binform_common.parameters import Array, Flat, ParameterError, get_matrix, put_matrix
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
    names = [t for t, _ in topics]
    out: Flat = {
        "namespace": run_topics.full_namespace(namespace),
        "port": int(port),
        "host": host,
        "display_rate_hz": float(display_rate_hz),
        "wait_for_start": bool(wait_for_start),
        "topics": names,
        "types": [t for _, t in topics],
        "agents": scenario.n,
        "heads": [h for h, _ in scenario.edges],
        "tails": [t for _, t in scenario.edges],
    }
    put_matrix(out, "z_star", scenario.z_star)
    from_parameters(out)  # refuse now what the node would refuse later
    return out


def _need(params: Flat, name: str) -> Any:
    if name not in params:
        raise ParameterError(f"view parameter {name!r} is missing; write it with view_parameters")
    return params[name]


def from_parameters(params: Flat) -> ViewConfig:
    """The view's configuration; ParameterError naming the parameter and the fix."""
    port = _need(params, "port")
    if not isinstance(port, int) or isinstance(port, bool) or not 0 <= port <= 65535:
        raise ParameterError(f"view parameter 'port' = {port!r}: give 0..65535 (0: any free)")
    rate = _need(params, "display_rate_hz")
    if not isinstance(rate, (int, float)) or not 0 < float(rate) <= MAX_RATE_HZ:
        raise ParameterError(
            f"view parameter 'display_rate_hz' = {rate!r}: give a rate in (0, {MAX_RATE_HZ:g}]"
        )
    topics = [str(t) for t in _need(params, "topics")]
    types = [str(t) for t in _need(params, "types")]
    if len(topics) != len(types):
        raise ParameterError(
            f"view parameters 'topics' ({len(topics)}) and 'types' ({len(types)}) must be "
            "of the same length: one type per topic"
        )
    n = _need(params, "agents")
    if not isinstance(n, int) or n < 1:
        raise ParameterError(f"view parameter 'agents' = {n!r}: give the number of agents, >= 1")
    heads = tuple(int(h) for h in _need(params, "heads"))
    tails = tuple(int(t) for t in _need(params, "tails"))
    _need(params, "z_star")
    z_star = np.atleast_2d(get_matrix(params, "z_star"))
    if not (len(heads) == len(tails) == z_star.shape[0]):
        raise ParameterError(
            f"view parameters 'heads' ({len(heads)}), 'tails' ({len(tails)}) and 'z_star' "
            f"({z_star.shape[0]} rows) must have one entry per edge"
        )
    bad = [a for a in heads + tails if not 1 <= a <= n]
    if bad:
        raise ParameterError(f"view parameters 'heads'/'tails' name agent {bad[0]}: use 1..{n}")
    if not 1 <= z_star.shape[1] <= 3:
        raise ParameterError(f"view parameter 'z_star' has {z_star.shape[1]} columns: use 1..3")
    return ViewConfig(
        port=port,
        host=str(params.get("host", DEFAULT_HOST)),
        display_rate_hz=float(rate),
        topics=tuple(topics),
        types=tuple(types),
        n=n,
        heads=heads,
        tails=tails,
        z_star=z_star,
        wait_for_start=bool(params.get("wait_for_start", False)),
        namespace=_namespace(params),
    )


def _namespace(params: Flat) -> str:
    namespace = str(params.get("namespace", run_topics.ROOT))
    problem = run_topics.namespace_problem(namespace)
    if problem is not None:
        raise ParameterError(f"view parameter 'namespace': {problem}")
    return run_topics.full_namespace(namespace)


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
