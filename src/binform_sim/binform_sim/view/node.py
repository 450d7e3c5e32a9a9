"""The live view: a run's topics, a 3D scene of the formation and its error over the
Foxglove WebSocket protocol (foxglove-sdk).

``python -m binform_sim.view.node --ros-args --params-file FILE`` (parameters:
``binform_sim.view.config``). The view is outside the lockstep and must never slow or hold
the loop:

- it subscribes to a topic only while a client watches its channel (or the scene and error
  channels, which need every odometry topic; the signs they show are the coarse sensor's
  law applied to those positions, ``binform_sensor.quantizer``, not another subscription):
  a view nobody watches has no endpoint on the loop's topics;
- its subscriptions are best effort with a history of one (a reliable writer does not wait
  for a best-effort reader, and nothing queues up), raw CDR bytes;
- it has no executor: the middleware keeps the latest sample of each topic, and
  ``display_rate_hz`` times a second the view takes that one sample per topic, so its Python
  work is bounded by the display rate, not by the step rate;
- it announces nothing on /binform/ready and is no peer of the plant sim's flow control;
  with ``wait_for_start`` it subscribes to nothing until SIGUSR1 (``binform run`` sends it
  once every node is ready), so it never counts in anyone's start-up barrier, while a
  client can connect (and see the channels) before the run starts.

Each forwarded topic is a Foxglove channel with message encoding ``cdr`` and schema
encoding ``ros2msg`` (``binform_sim.view.schemas``), the bytes as received; every message is
logged at its simulation stamp (the header stamp; the last element of a controller state),
the stamps the bag uses, and the server's time follows it. Two more channels: the scene
(foxglove.SceneUpdate: ``binform_sim.view.scene``) and the formation error (JSON). SIGINT or
SIGTERM stops the server (its port is released) and the node exits 0.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from dataclasses import dataclass
from types import FrameType
from typing import Any

import foxglove
import numpy as np
from foxglove.channels import SceneUpdateChannel
from foxglove.messages import (
    Color,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    Timestamp,
    Vector3,
)
from foxglove.websocket import Capability
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from binform_common import topics, wire
from binform_common.exit_codes import EXIT_FAILED, EXIT_INVALID, EXIT_OK
from binform_common.parameters import ParameterError
from binform_common.reports import report
from binform_common.ros.message_types import message_class
from binform_common.ros.process import ros_context, tear_down
from binform_sensor.quantizer import binary_sign, edge_errors, formation_error
from binform_sim.scenario.graph import desired_positions
from binform_sim.view import scene as formation
from binform_sim.view.config import (
    ERROR_SCHEMA,
    ERROR_SCHEMA_NAME,
    ERROR_TOPIC,
    READY_LINE,
    SCENE_TOPIC,
    ViewConfig,
    from_parameters,
)
from binform_sim.view.schemas import ENCODING, MESSAGE_ENCODING, ros2msg_definition, typestore

VIEW_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.BEST_EFFORT,
    durability=DurabilityPolicy.VOLATILE,
)


def _color(c: formation.Color) -> Color:
    return Color(r=c[0], g=c[1], b=c[2], a=c[3])


def _point(p: formation.Point) -> Point3:
    return Point3(x=p[0], y=p[1], z=p[2])


IDENTITY = Pose(position=Vector3(x=0.0, y=0.0, z=0.0), orientation=Quaternion(w=1.0))


def scene_update(scene: formation.Scene, stamp_ns: int) -> SceneUpdate:
    """One entity ``formation`` in the world frame, replaced by each update."""
    spheres = [
        SpherePrimitive(
            pose=Pose(
                position=Vector3(x=s.center[0], y=s.center[1], z=s.center[2]),
                orientation=Quaternion(w=1.0),
            ),
            size=Vector3(x=s.diameter, y=s.diameter, z=s.diameter),
            color=_color(s.color),
        )
        for s in scene.spheres
    ]
    lines = []
    for line in scene.lines:  # a line list: one pair of points per coloured segment
        points, colors = [], []
        for a, color in enumerate(line.colors):
            points += [_point(line.points[a]), _point(line.points[a + 1])]
            colors += [_color(color)] * 2
        lines.append(
            LinePrimitive(
                type=LinePrimitiveLineType.LineList,
                pose=IDENTITY,
                thickness=line.thickness,
                points=points,
                colors=colors,
            )
        )
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    entity = SceneEntity(
        timestamp=Timestamp(sec, nsec),
        frame_id=topics.WORLD_FRAME,
        id="formation",
        spheres=spheres,
        lines=lines,
    )
    return SceneUpdate(entities=[entity])


def _unused(_: object) -> None:
    """The subscriptions' callback, never called: the view takes samples itself."""


@dataclass
class Forward:
    """A topic forwarded as a channel; subscribed only while the channel is watched."""

    topic: str
    msgtype: str
    channel: foxglove.Channel
    sub: Any = None


class View:
    """The subscriptions, the Foxglove channels, and one display tick."""

    def __init__(self, node: Node, cfg: ViewConfig, context: foxglove.Context) -> None:
        self.cfg = cfg
        self._store = typestore()
        self.node = node
        self.forwards: list[Forward] = []
        for topic, msgtype in zip(cfg.topics, cfg.types):
            schema = foxglove.Schema(
                name=msgtype, encoding=ENCODING, data=ros2msg_definition(msgtype).encode()
            )
            channel = foxglove.Channel(
                topic, schema=schema, message_encoding=MESSAGE_ENCODING, context=context
            )
            self.forwards.append(Forward(topic, msgtype, channel))
        self.scene_channel = SceneUpdateChannel(cfg.named(SCENE_TOPIC), context=context)
        self.error_channel = foxglove.Channel(
            cfg.named(ERROR_TOPIC),
            schema=foxglove.Schema(
                name=ERROR_SCHEMA_NAME,
                encoding="jsonschema",
                data=json.dumps(ERROR_SCHEMA).encode(),
            ),
            message_encoding="json",
            context=context,
        )
        self.odom = {cfg.named(topics.odom(i)): i - 1 for i in range(1, cfg.n + 1)}
        self.x = np.full((cfg.n, cfg.p), np.nan)
        self.shape = desired_positions(cfg.n, cfg.edges, cfg.z_star)
        self.ends = cfg.ends
        self.following = True  # False: subscribe to nothing yet (wait_for_start)
        self.latest_ns = -1  # the newest stamp of the last tick that took a sample
        self.forwarded = self.scenes = 0

    def _decode_state(self, topic: str, msgtype: str, data: bytes) -> None:
        p = self._store.deserialize_cdr(data, msgtype).pose.pose.position
        self.x[self.odom[topic]] = (p.x, p.y, p.z)[: self.cfg.p]

    def _follow(self, forward: Forward, wanted: bool) -> None:
        """Subscribe while someone looks at the topic (or at the scene it feeds), else not:
        a view nobody watches costs the run nothing."""
        if wanted and forward.sub is None:
            forward.sub = self.node.create_subscription(
                message_class(forward.msgtype), forward.topic, _unused, VIEW_QOS, raw=True
            )
        elif not wanted and forward.sub is not None:
            self.node.destroy_subscription(forward.sub)
            forward.sub = None

    def tick(self) -> None:
        """Take the latest sample of every topic someone looks at and forward it; then, if
        an odometry or sign sample came, the scene and the formation error, stamped with the
        newest sample of this tick (a looping replay goes back in time, and so does the view)."""
        wants_state = self.scene_channel.has_sinks() or self.error_channel.has_sinks()
        newest, state_changed = -1, False
        for forward in self.forwards:
            topic, msgtype, channel = forward.topic, forward.msgtype, forward.channel
            state = wants_state and topic in self.odom
            watched = channel.has_sinks()
            self._follow(forward, self.following and (state or watched))
            sub = forward.sub
            if sub is None:
                continue
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, True)
            if taken is None:
                continue
            data = bytes(taken[0])
            stamp = wire.stamp_reader(msgtype)(data)
            newest = max(newest, stamp)
            if watched:
                channel.log(data, log_time=stamp)
                self.forwarded += 1
            if state:
                self._decode_state(topic, msgtype, data)
                state_changed = True
        if newest >= 0:
            self.latest_ns = newest
        if state_changed and not np.isnan(self.x).any():
            self._publish_state(self.latest_ns)

    def _publish_state(self, stamp: int) -> None:
        heads, tails = self.ends
        z_tilde = edge_errors(self.x, heads, tails, self.cfg.z_star)
        # The sensor's own law on the same positions (eq. b1): what /edge_k/sign carries, at
        # no extra subscription on the loop's topics.
        signs = binary_sign(z_tilde)
        scene = formation.formation_scene(self.x, heads, tails, signs, self.shape)
        self.scene_channel.log(scene_update(scene, stamp), log_time=stamp)
        norms = np.sqrt(np.sum(z_tilde**2, axis=1))
        self.error_channel.log(
            {
                "t": stamp * 1e-9,
                "error": float(formation_error(z_tilde)),
                "z_tilde_norm": [float(v) for v in norms],
                "z_tilde": [dict(zip("xyz", map(float, formation.point3(z)))) for z in z_tilde],
            },
            log_time=stamp,
        )
        self.scenes += 1


class _Signals:
    """SIGINT/SIGTERM: stop. SIGUSR1: the run has started (see ``wait_for_start``)."""

    def __init__(self) -> None:
        self.requested = False
        self.started = False
        signal.signal(signal.SIGINT, self._on_stop)
        signal.signal(signal.SIGTERM, self._on_stop)
        signal.signal(signal.SIGUSR1, self._on_start)

    def _on_stop(self, signum: int, frame: FrameType | None) -> None:
        self.requested = True

    def _on_start(self, signum: int, frame: FrameType | None) -> None:
        self.started = True


def _parameters(node: Node) -> dict[str, Any]:
    names = node.list_parameters([], 0).names
    return {name: node.get_parameter(name).value for name in names}


def main(argv: list[str] | None = None) -> int:
    """Serve until SIGINT/SIGTERM; 0 then, 2 for bad parameters, 1 if serving fails."""
    args = sys.argv[1:] if argv is None else argv
    stop = _Signals()  # before the server listens: SIGUSR1 must never find the default
    context = ros_context(args)
    node = server = None
    try:
        node = Node(
            "view",
            context=context,
            automatically_declare_parameters_from_overrides=True,
            enable_rosout=False,
            start_parameter_services=False,
            parameter_overrides=[Parameter("start_type_description_service", value=False)],
        )
        try:
            cfg = from_parameters(_parameters(node))
        except (ParameterError, ValueError, TypeError) as exc:
            print(f"error: {exc}", file=sys.stderr, flush=True)
            return EXIT_INVALID
        channels = foxglove.Context()
        view = View(node, cfg, channels)
        try:
            server = foxglove.start_server(
                name="binform",
                host=cfg.host,
                port=cfg.port,
                capabilities=[Capability.Time],
                context=channels,
            )
        except Exception as exc:  # the SDK raises its own error types (e.g. port in use)
            print(f"error: cannot serve on {cfg.host}:{cfg.port}: {exc}", file=sys.stderr)
            return EXIT_FAILED
        print(f"{READY_LINE}{cfg.host}:{server.port}", flush=True)
        period = 1.0 / cfg.display_rate_hz
        next_tick = time.monotonic()
        while not stop.requested:
            view.following = stop.started or not cfg.wait_for_start
            view.tick()
            if view.latest_ns >= 0:
                server.broadcast_time(view.latest_ns)
            next_tick += period
            delay = next_tick - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                next_tick = time.monotonic()
        print(f"view: forwarded {view.forwarded} messages, {view.scenes} scenes", flush=True)
        return EXIT_OK
    finally:
        if server is not None:
            server.stop()
        tear_down(context, [node] if node is not None else [])
        report("resources", cpu_s=time.process_time())


if __name__ == "__main__":
    sys.exit(main())
