"""Fixed-layout CDR codecs for the message types on the lockstep path.

Building and converting rclpy message objects costs more than the rest of a step (Odometry
carries two 36-double covariances), so the nodes publish pre-laid-out bytes with
``publisher.publish(bytes)`` and read ``raw=True`` subscriptions with :mod:`struct`. The
bytes are standard ROS 2 CDR (little endian, XCDR1) of the standard types: any subscriber
reads them as usual. A layout is fixed once its strings (frame ids, labels) and array sizes
are fixed, which they are for the life of a node. ``tests/unit/test_wire.py`` checks every
codec against rclpy's own serializer.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from binform_common.topics import ARRAY_TYPE

ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR_LE
_STAMP = struct.Struct("<iI")
_DOUBLE = struct.Struct("<d")


def header_stamp_ns(data: bytes | memoryview) -> int:
    """The stamp (ns) of a serialized Clock or stamped message: the builtin Time each starts
    with, after the encapsulation."""
    sec, nanosec = _STAMP.unpack_from(data, 4)
    return int(sec) * 1_000_000_000 + int(nanosec)


def last_double_stamp_ns(data: bytes | memoryview) -> int:
    """The stamp (ns) of a serialized controller state: its last double, in seconds."""
    return round(float(_DOUBLE.unpack_from(data, len(data) - 8)[0]) * 1e9)


def stamp_reader(msgtype: str) -> Callable[[bytes], int]:
    """The simulation time (ns) of a serialized message of a binform step topic of this
    type, as the recorder logs it."""
    if msgtype == ARRAY_TYPE:
        return last_double_stamp_ns
    return header_stamp_ns  # Clock and every stamped type start with a builtin Time


class _Layout:
    """Accumulates a struct format, inserting CDR alignment padding (relative to the
    payload, i.e. after the 4-byte encapsulation header)."""

    def __init__(self) -> None:
        self.fmt = ["<4s"]
        self.offset = 0

    def _align(self, size: int) -> None:
        pad = -self.offset % size
        if pad:
            self.fmt.append(f"{pad}x")
            self.offset += pad

    def ints(self, code: str, count: int = 1) -> _Layout:
        self._align(4)
        self.fmt.append(f"{count}{code}")
        self.offset += 4 * count
        return self

    def doubles(self, count: int) -> _Layout:
        if count:
            self._align(8)
            self.fmt.append(f"{count}d")
            self.offset += 8 * count
        return self

    def string(self, text: str) -> _Layout:
        data = text.encode() + b"\0"
        self.ints("I")
        self.fmt.append(f"{len(data)}s")
        self.offset += len(data)
        return self

    def header(self, frame_id: str) -> _Layout:
        return self.ints("i").ints("I").string(frame_id)

    def build(self) -> struct.Struct:
        return struct.Struct("".join(self.fmt))


def _strings(*texts: str) -> list[object]:
    args: list[object] = []
    for text in texts:
        data = text.encode() + b"\0"
        args += [len(data), data]
    return args


class ClockCodec:
    """rosgraph_msgs/msg/Clock."""

    def __init__(self) -> None:
        self._s = _Layout().ints("i").ints("I").build()

    def encode(self, sec: int, nanosec: int) -> bytes:
        return self._s.pack(ENCAPSULATION, sec, nanosec)

    def decode(self, data: bytes) -> tuple[int, int]:
        _, sec, nanosec = self._s.unpack(data)
        return sec, nanosec


@dataclass
class StampedDoublesCodec:
    """Header + a fixed number of doubles: Vector3Stamped (3), TwistStamped and
    WrenchStamped (6). ``decode`` returns (sec, nanosec, values)."""

    frame_id: str
    count: int

    def __post_init__(self) -> None:
        self._s = _Layout().header(self.frame_id).doubles(self.count).build()
        self._frame = _strings(self.frame_id)

    def encode(self, sec: int, nanosec: int, values: Sequence[float]) -> bytes:
        return self._s.pack(ENCAPSULATION, sec, nanosec, *self._frame, *values)

    @property
    def values_offset(self) -> int:
        """Byte offset of the first double in a serialized message."""
        return self._s.size - 8 * self.count

    def decode(self, data: bytes | memoryview) -> tuple[int, int, tuple[float, ...]]:
        if len(data) != self._s.size:
            raise ValueError(
                f"expected {self._s.size} bytes (frame_id {self.frame_id!r}), got {len(data)}"
            )
        fields = self._s.unpack(data)
        return fields[1], fields[2], fields[5:]


def vector3_stamped(frame_id: str) -> StampedDoublesCodec:
    return StampedDoublesCodec(frame_id, 3)


def twist_stamped(frame_id: str) -> StampedDoublesCodec:
    """linear (3) then angular (3); WrenchStamped has the same layout (force, torque)."""
    return StampedDoublesCodec(frame_id, 6)


wrench_stamped = twist_stamped


class OdometryCodec:
    """nav_msgs/msg/Odometry with zero covariances and identity orientation."""

    _ZERO36 = (0.0,) * 36

    def __init__(self, frame_id: str, child_frame_id: str) -> None:
        layout = _Layout().header(frame_id).string(child_frame_id)
        self._s = layout.doubles(7 + 36 + 6 + 36).build()
        self._strings = _strings(frame_id, child_frame_id)
        self._position = self._s.size - 8 * (7 + 36 + 6 + 36)

    def encode(
        self, sec: int, nanosec: int, position: Sequence[float], velocity: Sequence[float]
    ) -> bytes:
        f, c = self._strings[:2], self._strings[2:]
        return self._s.pack(
            ENCAPSULATION,
            sec,
            nanosec,
            *f,
            *c,
            *position,
            0.0,
            0.0,
            0.0,
            1.0,
            *self._ZERO36,
            *velocity,
            0.0,
            0.0,
            0.0,
            *self._ZERO36,
        )

    def decode_position(self, data: bytes | memoryview) -> tuple[int, int, tuple[float, ...]]:
        """(sec, nanosec, (x, y, z)) without unpacking the covariances."""
        if len(data) != self._s.size:
            raise ValueError(f"expected {self._s.size} bytes, got {len(data)}")
        sec, nanosec = struct.unpack_from("<iI", data, 4)
        return sec, nanosec, struct.unpack_from("<3d", data, self._position)

    @property
    def position_offset(self) -> int:
        """Byte offset of pose.pose.position.x in a serialized message."""
        return self._position


class Float64ArrayCodec:
    """std_msgs/msg/Float64MultiArray with fixed labelled dimensions (stride = size)."""

    def __init__(self, labels: Sequence[str], sizes: Sequence[int]) -> None:
        layout = _Layout().ints("I")
        args: list[object] = [len(labels)]
        for label, size in zip(labels, sizes):
            layout.string(label).ints("I", 2)
            args += [*_strings(label), size, size]
        layout.ints("I").ints("I")  # data_offset, len(data)
        self.count = int(sum(sizes))
        self._s = layout.doubles(self.count).build()
        self._prefix = [*args, 0, self.count]

    def encode(self, values: Sequence[float]) -> bytes:
        return self._s.pack(ENCAPSULATION, *self._prefix, *values)

    def decode(self, data: bytes | memoryview) -> tuple[float, ...]:
        return self._s.unpack(data)[-self.count :] if self.count else ()


def string_message(text: str) -> bytes:
    """std_msgs/msg/String as a subscriber in another process receives it: Fast DDS pads a
    serialized payload with zeros to a multiple of 4 bytes (rclpy's serialize_message does
    not), and a recorder stores what it receives."""
    data = text.encode() + b"\0"
    payload = ENCAPSULATION + struct.pack("<I", len(data)) + data
    return payload + b"\0" * (-len(payload) % 4)


def array_layout(data: bytes | memoryview) -> tuple[list[str], list[int], int]:
    """(labels, sizes, offset of data[0]) of a serialized Float64MultiArray: what a reader
    needs to unpack the labelled parts of, e.g., /agent_i/controller_state."""
    offset = 4  # after the encapsulation header; alignment is relative to offset 4

    def uint32() -> int:
        nonlocal offset
        offset += -(offset - 4) % 4
        (value,) = struct.unpack_from("<I", data, offset)
        offset += 4
        return int(value)

    labels, sizes = [], []
    for _ in range(uint32()):
        length = uint32()
        labels.append(bytes(data[offset : offset + length - 1]).decode())
        offset += length
        sizes.append(uint32())
        uint32()  # stride
    uint32()  # data_offset
    uint32()  # len(data)
    offset += -(offset - 4) % 8
    return labels, sizes, offset
