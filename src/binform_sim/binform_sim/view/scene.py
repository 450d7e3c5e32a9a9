"""The formation as a 3D scene, ROS-free: agents, edges coloured by their signs, the ghost of
the desired shape, and the formation error.

Notation as in the paper (Sec. 2): positions x_i in R^p, edges k = (head, tail) with
z_k = x_head - x_tail, i.e. z = (B^T (x) I_p) x (eq. a8), the desired z*, the error
z~_k = z_k - z*_k and the one bit per axis that the agents receive,
s_k = sign(z~_k) with sign(0) = +1 (eq. b1). The formation error is
e = max_k |z~_k|; z, z~ and e are the sensor's own (``binform_sensor.quantizer``:
``relative_positions``, ``edge_errors``, ``formation_error``), the edges' ends 0-based
index arrays (``quantizer.edge_ends``).

The scene is plain data (:class:`Scene`); ``binform_sim.view.node`` turns it into a
foxglove.SceneUpdate. Everything is in the ``world`` frame; p < 3 is padded with zeros.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from binform_sensor.quantizer import Ends

Array = NDArray[np.float64]
Color = tuple[float, float, float, float]
Point = tuple[float, float, float]

TOO_LARGE: Color = (0.95, 0.45, 0.1, 1.0)  # s = +1: z_k - z*_k >= 0 on that axis
TOO_SMALL: Color = (0.15, 0.45, 0.95, 1.0)  # s = -1: z_k - z*_k < 0 on that axis
UNKNOWN: Color = (0.6, 0.6, 0.6, 1.0)  # no sign received yet
EDGE: Color = (0.85, 0.85, 0.85, 0.6)
GHOST: Color = (0.7, 0.7, 0.7, 0.3)
AGENT_COLORS: tuple[Color, ...] = (
    (0.12, 0.47, 0.71, 1.0),
    (1.0, 0.5, 0.05, 1.0),
    (0.17, 0.63, 0.17, 1.0),
    (0.84, 0.15, 0.16, 1.0),
    (0.58, 0.4, 0.74, 1.0),
    (0.55, 0.34, 0.29, 1.0),
    (0.89, 0.47, 0.76, 1.0),
    (0.5, 0.5, 0.5, 1.0),
    (0.74, 0.74, 0.13, 1.0),
    (0.09, 0.75, 0.81, 1.0),
)


@dataclass(frozen=True)
class Sphere:
    """An agent (or its ghost): centre, diameter, colour."""

    id: str
    center: Point
    diameter: float
    color: Color


@dataclass(frozen=True)
class Line:
    """A polyline (a line strip) with one colour per segment."""

    id: str
    points: tuple[Point, ...]
    colors: tuple[Color, ...]
    thickness: float


@dataclass(frozen=True)
class Scene:
    """What the 3D panel shows at one instant."""

    spheres: list[Sphere] = field(default_factory=list)
    lines: list[Line] = field(default_factory=list)


def ghost_positions(x: Array, shape: Array) -> Array:
    """The desired shape placed at the agents' current centroid (a translation only: the
    paper's formation is defined up to translation, and z* fixes its orientation)."""
    return np.asarray(shape + x.mean(axis=0), dtype=float)


def sign_color(sign: float) -> Color:
    """Orange for +1 (that component of z_k is at least z*_k), blue for -1, grey for none."""
    if sign > 0:
        return TOO_LARGE
    if sign < 0:
        return TOO_SMALL
    return UNKNOWN


def point3(v: Sequence[float] | Array) -> Point:
    """A position of R^p, p <= 3, as an (x, y, z) point (missing axes 0)."""
    values = [float(a) for a in v][:3]
    values += [0.0] * (3 - len(values))
    return (values[0], values[1], values[2])


def axis_legs(tail: Array, head: Array) -> tuple[Point, ...]:
    """The staircase tail -> head moving along one axis at a time (p + 1 points): leg a
    is z_k's component a, so its colour can show sign(z~_k) on axis a."""
    corner = np.array(tail, dtype=float)
    points = [point3(corner)]
    for a in range(corner.size):
        corner[a] = head[a]
        points.append(point3(corner))
    return tuple(points)


def formation_scene(
    x: Array,
    heads: Ends,
    tails: Ends,
    signs: Array | None,
    shape: Array,
    diameter: float = 0.2,
) -> Scene:
    """The scene at one instant.

    ``x``: positions (N, p); ``heads``, ``tails``: the edges' ends (0-based); ``signs``:
    s_k per edge and axis (M, p), or None (or a row of zeros) where not yet known;
    ``shape``: the desired positions (:func:`binform_sim.scenario.graph.desired_positions`).
    Per agent a sphere; per edge a thin straight line tail -> head and its axis staircase
    (:func:`axis_legs`), leg a coloured by the sign on axis a; the ghost: the desired shape
    at the agents' centroid (translucent spheres and edges)."""
    x = np.asarray(x, dtype=float)
    n, p = x.shape
    scene = Scene()
    for i in range(n):
        color = AGENT_COLORS[i % len(AGENT_COLORS)]
        scene.spheres.append(Sphere(f"agent_{i + 1}", point3(x[i]), diameter, color))
    ghost = ghost_positions(x, shape)
    for i in range(n):
        scene.spheres.append(Sphere(f"ghost_{i + 1}", point3(ghost[i]), diameter, GHOST))
    for k, (head, tail) in enumerate(zip(heads, tails)):
        h, t = x[head], x[tail]
        scene.lines.append(Line(f"edge_{k + 1}", (point3(t), point3(h)), (EDGE,), 0.01))
        row = signs[k] if signs is not None else np.zeros(p)
        colors = tuple(sign_color(float(row[a])) for a in range(p))
        scene.lines.append(Line(f"edge_{k + 1}_sign", axis_legs(t, h), colors, 0.03))
        gh, gt = ghost[head], ghost[tail]
        scene.lines.append(Line(f"ghost_edge_{k + 1}", (point3(gt), point3(gh)), (GHOST,), 0.01))
    return scene
