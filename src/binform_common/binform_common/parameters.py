"""Node parameters as flat dotted names (what rclpy sees) and nested YAML (what a
``node: ros__parameters:`` file holds). Matrices travel as row-major double arrays with
their shape, and floats are written with repr() so that they round-trip exactly."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
Flat = dict[str, Any]


class ParameterError(ValueError):
    """A node parameter outside its domain; the message names the parameter."""


def put_matrix(out: Flat, name: str, a: Array) -> None:
    """Store a vector or matrix as ``name`` (doubles, row-major) and ``name_shape`` (ints)."""
    a = np.asarray(a, dtype=float)
    out[name] = [float(v) for v in a.ravel()]
    out[f"{name}_shape"] = [int(s) for s in a.shape]


def get_matrix(params: Flat, name: str) -> Array:
    """Inverse of :func:`put_matrix`."""
    shape = tuple(int(s) for s in params[f"{name}_shape"])
    return np.array(params[name], dtype=float).reshape(shape)


def nest(flat: Flat) -> dict[str, Any]:
    """{'a.b': 1} -> {'a': {'b': 1}}, the form of a ros__parameters YAML block."""
    out: dict[str, Any] = {}
    for key, value in flat.items():
        *parents, leaf = key.split(".")
        node = out
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return out


def parameters_file(node_name: str, flat: Flat) -> dict[str, Any]:
    """The document of a ROS 2 parameters file for one node."""
    return {node_name: {"ros__parameters": nest(flat)}}
