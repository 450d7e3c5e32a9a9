"""A recorded run back into a :class:`Trajectory`, from the bag alone.

The latched /binform/scenario says what ran; each topic's messages have one fixed layout,
so a topic is decoded at once with numpy from its (messages x size) bytes. Signals the bag
does not carry (v*, the disturbance exosystems' states) are recomputed from the scenario
exactly as the reference run computes them.

A bag is read from its MCAP indexes without a per-message Python loop
(:mod:`binform_sim.bag.mcap_index`); a bag that cannot be read exactly that way (compressed,
split, a topic of variable message size, ...) is read message by message with rosbags,
with the same result.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path, PurePath
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.metadata import parse_qos

from binform_agent.rejection import InternalModelRejection, ObserverRejection
from binform_common import topics
from binform_common.discretize import Array, expm
from binform_common.exosystem import orbit as stepped_orbit
from binform_common.stamps import seconds
from binform_common.wire import OdometryCodec, array_layout, vector3_stamped
from binform_sim.bag import mcap_index, recovery
from binform_sim.bag.resample import grid_ns, zero_order_hold
from binform_sim.scenario import Scenario, parse_scenario
from binform_sim.trajectory import Trajectory, held_over

# A topic's messages: (messages x size) bytes when all have one size, else a list of bytes.
# Both support len(), indexing and slicing; .nbytes / sum(map(len, ...)) give the bytes.
Messages = NDArray[np.uint8] | list[bytes]


class BagError(RuntimeError):
    """The bag is missing, unreadable, or not a binform run."""


def read_raw(bag: Path, wanted: set[str] | None = None) -> dict[str, Messages]:
    """Raw messages per topic, in log order (ties in write order), topics in the order of
    their first message; every fixed-size topic as a (messages x size) uint8 array."""
    bag = Path(bag)
    if recovery.unclosed_files(bag) or not (bag / "metadata.yaml").is_file():
        raise BagError(
            f"{bag} is not a rosbag2 directory (no metadata.yaml); a recording that was "
            f"never closed (recorder killed, disk full) is rebuilt by `binform bag recover`"
        )
    try:
        return read_raw_indexed(bag, wanted)
    except mcap_index.Unsupported:
        return read_raw_rosbags(bag, wanted)


def read_raw_rosbags(bag: Path, wanted: set[str] | None = None) -> dict[str, Messages]:
    """:func:`read_raw` message by message with rosbags' reader (any bag rosbags reads)."""
    out: dict[str, list[bytes]] = {}
    with Reader(bag) as reader:
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for connection, _, data in reader.messages(connections=connections):
            out.setdefault(connection.topic, []).append(data)
    return {
        topic: _block(msgs) if len({len(m) for m in msgs}) == 1 else msgs
        for topic, msgs in out.items()
    }


def _block(messages: Messages) -> NDArray[np.uint8]:
    """Equal-sized messages as one (messages x size) array."""
    if isinstance(messages, np.ndarray):
        return messages
    if not messages:
        return np.zeros((0, 0), dtype=np.uint8)
    return np.frombuffer(b"".join(messages), dtype=np.uint8).reshape(len(messages), -1)


def read_raw_indexed(bag: Path, wanted: set[str] | None = None) -> dict[str, Messages]:
    """:func:`read_raw` from the MCAP indexes (:mod:`binform_sim.bag.mcap_index`); raises
    :class:`mcap_index.Unsupported` for a bag it cannot read exactly as rosbags reads it."""

    try:
        info: Any = yaml.load(
            (bag / "metadata.yaml").read_text(),
            Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader),
        )
        info = info["rosbag2_bagfile_information"]
        files = list(info["relative_file_paths"])
        mode = str(info.get("compression_mode", "") or "").lower()
        storage, version = info["storage_identifier"], int(info["version"])
        entries = [x["topic_metadata"] for x in info["topics_with_message_count"]]
        connections = [
            (
                x["name"],
                x["type"],
                x["serialization_format"],
                parse_qos(x.get("offered_qos_profiles", [])),
            )
            for x in entries
        ]
    except Exception as exc:  # rosbags' reader reports what is wrong with it
        raise mcap_index.Unsupported(f"metadata.yaml: {exc}") from exc
    if storage != "mcap" or len(files) != 1 or mode not in ("", "none") or version > 9:
        raise mcap_index.Unsupported(
            f"{storage} bag of {len(files)} files, compression {mode!r}, version {version}"
        )
    if any(fmt != "cdr" for _, _, fmt, _ in connections):
        raise mcap_index.Unsupported("a serialization format other than cdr")
    path = bag / PurePath(files[0]).name
    if not path.is_file():
        raise mcap_index.Unsupported(f"{path} is missing")
    chosen = [c for c in connections if wanted is None or c[0] in wanted]
    chosen = chosen or connections  # as rosbags: an empty selection selects every connection

    def select(channel: mcap_index.Channel) -> bool:
        """The channels rosbags' directory reader yields for the chosen connections."""
        schema = channel.schema or "__schemaless__"
        qos = channel.metadata.get("offered_qos_profiles")
        return any(
            channel.topic == topic
            and schema == msgtype
            and channel.message_encoding == fmt
            and (parse_qos(qos) if qos is not None else []) == offered
            for topic, msgtype, fmt, offered in chosen
        )

    return {topic: m.data for topic, m in mcap_index.read_topics(path, select).items()}


def read_run(bag: Path) -> tuple[dict[str, Messages], str]:
    """:func:`read_raw` of a binform run's bag in the run's own topic names, and the run's
    namespace: a run under ``--namespace team_a`` recorded /team_a/agent_1/odom, read as
    /agent_1/odom, namespace "/team_a" ("/" for the root; binform_common.topics)."""
    raw = read_raw(bag)
    namespace = topics.namespace_of(raw) or topics.ROOT
    return {topics.rooted(namespace, topic): m for topic, m in raw.items()}, namespace


def topic_stats(
    raw: dict[str, Messages], bag: Path, namespace: str = topics.ROOT
) -> dict[str, dict[str, Any]]:
    """Messages and serialized bytes per recorded topic (types from the bag's connections),
    in the names of ``raw`` (:func:`read_run`'s: the run's own in its ``namespace``)."""
    with Reader(bag) as reader:
        types = {topics.rooted(namespace, c.topic): c.msgtype for c in reader.connections}
    return {
        topic: {
            "type": types.get(topic, "?"),
            "messages": len(msgs),
            "bytes": int(getattr(msgs, "nbytes", None) or sum(map(len, msgs))),
        }
        for topic, msgs in sorted(raw.items())
    }


def scenario_of(raw: dict[str, Messages], bag: Path) -> Scenario:
    if len(raw.get(topics.SCENARIO, [])) == 0:
        raise BagError(f"{bag} has no {topics.SCENARIO} message: not a binform run")
    data = bytes(raw[topics.SCENARIO][0])
    (length,) = np.frombuffer(data[4:8], dtype="<u4")
    text = data[8 : 8 + int(length) - 1].decode()
    return parse_scenario(yaml.safe_load(text), f"{bag} ({topics.SCENARIO})")


def _doubles(messages: Messages, offset: int, count: int) -> Array:
    """(len(messages), count) doubles at ``offset`` of equal-sized messages."""
    if len(messages) == 0:
        return np.zeros((0, count))
    block = _block(messages)
    return block[:, offset : offset + 8 * count].copy().view("<f8")


def _stamps_ns(messages: Messages) -> NDArray[np.int64]:
    block = _block(messages)
    sec = block[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64)
    nanosec = block[:, 8:12].copy().view("<u4")[:, 0].astype(np.int64)
    return sec * 1_000_000_000 + nanosec


def read_trajectory(bag: Path) -> tuple[Scenario, Trajectory]:
    """Scenario and every sample of every signal of a recorded run."""
    bag = Path(bag)
    return trajectory_from_raw(read_run(bag)[0], bag)


def trajectory_from_raw(raw: dict[str, Messages], bag: Path) -> tuple[Scenario, Trajectory]:
    """:func:`read_trajectory` from messages already read with :func:`read_run` (``bag``
    only names the source in errors)."""
    s = scenario_of(raw, bag)
    if is_realtime(raw):
        return realtime_trajectory(raw, bag, s)
    samples = min(len(v) for t, v in raw.items() if t != topics.SCENARIO)
    n, p, m = s.n, s.p, s.m
    vec_offset = vector3_stamped(topics.WORLD_FRAME).values_offset

    def per(topic_of: Callable[[int], str], count: int, codec_offset: int, entities: int) -> Array:
        out = np.empty((samples, entities, p))
        for e in range(entities):
            msgs = raw.get(topic_of(e + 1), [])[:samples]
            if len(msgs) < samples:
                raise BagError(f"{bag}: {topic_of(e + 1)} has {len(msgs)} of {samples} steps")
            out[:, e] = _doubles(msgs, codec_offset, count)[:, :p]
        return out

    x = np.empty((samples, n, p))
    for i in range(1, n + 1):
        offset = OdometryCodec(topics.WORLD_FRAME, f"agent_{i}").position_offset
        x[:, i - 1] = _doubles(raw[topics.odom(i)][:samples], offset, 3)[:, :p]
    xi = per(topics.velocity_error, 3, vec_offset, n)
    v_r = per(topics.cmd_vel, 6, vec_offset, n)  # same header as Vector3Stamped, 6 doubles
    u = per(topics.force, 6, vec_offset, n)
    signs = per(topics.edge_sign, 3, vec_offset, m)
    sent, signs = held_over(signs)
    t = seconds(_stamps_ns(raw[topics.CLOCK][:samples]))
    heads = [h - 1 for h, _ in s.edges]
    tails = [tl - 1 for _, tl in s.edges]
    traj = _recomputed(s, samples)
    traj.t, traj.x, traj.xi, traj.u, traj.v_r, traj.signs = t, x, xi, u, v_r, signs
    traj.sent = sent
    traj.z_error = np.ascontiguousarray(x[:, heads] - x[:, tails] - s.z_star)
    for i in range(1, n + 1):
        msgs = raw.get(topics.controller_state(i))
        if msgs is None or len(msgs) == 0:
            continue
        _fill_states(traj, i, msgs[:samples])
    traj.d_hat = np.full((samples, n, p), np.nan)
    for i in range(1, n + 1):
        rejection = s.agent_config(i).rejection
        if isinstance(rejection, (InternalModelRejection, ObserverRejection)):
            model = rejection.model  # d^_i = Gamma^d_i theta_i, every sample at once
            traj.d_hat[:, i - 1] = traj.theta[:, i - 1, : model.size] @ model.gamma.T
    traj.u_hat = np.where(np.isnan(traj.d_hat), u, u + np.nan_to_num(traj.d_hat))
    return s, traj


def is_realtime(raw: dict[str, Messages]) -> bool:
    """A realtime run's bag: it holds the nodes' realtime diagnostics."""
    return any(t.startswith(topics.REALTIME_PREFIX) for t in raw)


def realtime_trajectory(
    raw: dict[str, Messages], bag: Path, s: Scenario
) -> tuple[Scenario, Trajectory]:
    """A realtime bag (topics at their own rates) resampled by zero-order hold onto the
    odometry's regular time base t_j = j / odom_rate_hz, up to the last /clock
    (:mod:`binform_sim.bag.resample`). The scenario returned has dt = that period."""
    rates = s.rates
    period = round(1e9 / rates.odom_rate_hz)
    clock = raw.get(topics.CLOCK, [])
    if len(clock) == 0:
        raise BagError(f"{bag}: a realtime bag without /clock")
    grid = grid_ns(period, int(_stamps_ns(clock).max()))
    samples = grid.shape[0]
    duration = (samples - 1) * period * 1e-9
    sampled = replace(s, dt=period * 1e-9, duration=duration, realtime=rates)
    n, p, m = s.n, s.p, s.m
    vec_offset = vector3_stamped(topics.WORLD_FRAME).values_offset

    def held(topic: str, offset: int, count: int) -> Array:
        msgs = raw.get(topic, [])
        if len(msgs) == 0:
            raise BagError(f"{bag}: {topic} has no message")
        return zero_order_hold(_stamps_ns(msgs), _doubles(msgs, offset, count)[:, :p], grid)

    traj = _recomputed(sampled, samples)
    traj.t = seconds(grid)
    traj.x = np.stack(
        [
            held(topics.odom(i), OdometryCodec(topics.WORLD_FRAME, f"agent_{i}").position_offset, 3)
            for i in range(1, n + 1)
        ],
        axis=1,
    )
    traj.xi = np.stack([held(topics.velocity_error(i), vec_offset, 3) for i in range(1, n + 1)], 1)
    traj.v_r = np.stack([held(topics.cmd_vel(i), vec_offset, 6) for i in range(1, n + 1)], 1)
    traj.u = np.stack([held(topics.force(i), vec_offset, 6) for i in range(1, n + 1)], 1)
    traj.signs = np.stack([held(topics.edge_sign(k), vec_offset, 3) for k in range(1, m + 1)], 1)
    heads = [h - 1 for h, _ in s.edges]
    tails = [tl - 1 for _, tl in s.edges]
    traj.z_error = traj.x[:, heads] - traj.x[:, tails] - s.z_star
    for i in range(1, n + 1):
        msgs = raw.get(topics.controller_state(i))
        if msgs is None or len(msgs) == 0:
            continue
        labels, sizes, start = array_layout(bytes(msgs[0]))
        values = _doubles(msgs, start, sum(sizes))
        stamps = np.round(values[:, -1] * 1e9).astype(np.int64)
        states = zero_order_hold(stamps, values, grid)
        column = 0
        for label, size in zip(labels, sizes):
            if label != "stamp":
                getattr(traj, label)[:, i - 1, :size] = states[:, column : column + size]
            column += size
    traj.d_hat = np.full((samples, n, p), np.nan)
    for i in range(1, n + 1):
        rejection = s.agent_config(i).rejection
        if isinstance(rejection, (InternalModelRejection, ObserverRejection)):
            model = rejection.model
            traj.d_hat[:, i - 1] = traj.theta[:, i - 1, : model.size] @ model.gamma.T
    traj.u_hat = np.where(np.isnan(traj.d_hat), traj.u, traj.u + np.nan_to_num(traj.d_hat))
    return sampled, traj


def realtime_diagnostics(raw: dict[str, Messages]) -> dict[str, dict[str, float]]:
    """The last diagnostics message of each realtime node, by node name (labels from the
    message's own layout)."""
    out: dict[str, dict[str, float]] = {}
    for topic, msgs in raw.items():
        if not topic.startswith(topics.REALTIME_PREFIX) or len(msgs) == 0:
            continue
        last = bytes(msgs[-1])
        labels, sizes, start = array_layout(last)
        values = np.frombuffer(last, dtype="<f8", count=sum(sizes), offset=start)
        out[topic.removeprefix(topics.REALTIME_PREFIX)] = {
            label: float(v) for label, v in zip(labels, values)
        }
    return out


def _fill_states(traj: Trajectory, agent: int, msgs: Messages) -> None:
    """Unpack /agent_i/controller_state by the labels its layout carries (eta, theta,
    xi_hat, then the stamp)."""
    labels, sizes, start = array_layout(bytes(msgs[0]))
    total = sum(sizes)
    values = _doubles(msgs, start, total)
    column = 0
    for label, size in zip(labels, sizes):
        if label != "stamp":
            getattr(traj, label)[: values.shape[0], agent - 1, :size] = values[
                :, column : column + size
            ]
        column += size


def orbit(ad: Array, w0: Array, samples: int) -> Array:
    """w_k = Ad^k w0 for k < samples, by doubling: log2(samples) matrix products instead of
    one Python step per sample (agrees with the step-by-step recurrence to rounding)."""
    out = np.empty((samples, w0.shape[0]))
    out[0] = w0
    filled, power = 1, ad
    while filled < samples:
        count = min(filled, samples - filled)
        out[filled : filled + count] = out[:count] @ power.T
        filled += count
        power = power @ power
    return out


def _recomputed(s: Scenario, samples: int) -> Trajectory:
    """A blank Trajectory with v*, w^v and the disturbances, which bags do not carry,
    recomputed from the scenario; the rest is overwritten from the bag."""
    traj = Trajectory.blank(s, samples)
    traj.w_v = stepped_orbit(s.velocity.discretize(s.dt).ad, s.velocity.w0, samples)
    traj.v_star = s.velocity.outputs(traj.w_v)  # as the reference run steps them
    traj.d = np.zeros((samples, s.n, s.p))
    for i, dist in enumerate(s.disturbances):
        if dist is None:
            continue
        exo = dist.exosystem
        traj.w_d[:, i, : exo.size] = orbit(expm(exo.phi * s.dt), exo.w0, samples)
        traj.d[:, i] = traj.w_d[:, i, : exo.size] @ exo.gamma.T
    return traj
