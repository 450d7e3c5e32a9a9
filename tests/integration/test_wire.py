"""The hand-laid CDR bytes are exactly what rclpy's serializer reads and writes."""

import numpy as np
import pytest
from geometry_msgs.msg import TwistStamped, Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String

from binform_common import wire

SEC, NSEC = 1234, 567_000_000


def test_clock():
    codec = wire.ClockCodec()
    msg = deserialize_message(codec.encode(SEC, NSEC), Clock)
    assert (msg.clock.sec, msg.clock.nanosec) == (SEC, NSEC)
    assert codec.decode(serialize_message(msg)) == (SEC, NSEC)


@pytest.mark.parametrize("frame", ["", "world", "a_much_longer_frame_name"])
def test_vector3_stamped(frame):
    codec = wire.vector3_stamped(frame)
    msg = deserialize_message(codec.encode(SEC, NSEC, (1.0, -1.0, 0.0)), Vector3Stamped)
    assert msg.header.frame_id == frame and msg.header.stamp.nanosec == NSEC
    assert (msg.vector.x, msg.vector.y, msg.vector.z) == (1.0, -1.0, 0.0)
    assert codec.decode(serialize_message(msg)) == (SEC, NSEC, (1.0, -1.0, 0.0))


def test_twist_and_wrench_stamped():
    codec = wire.twist_stamped("world")
    msg = deserialize_message(codec.encode(SEC, NSEC, (1.5, 2.5, 0, 0, 0, -3)), TwistStamped)
    assert (msg.twist.linear.x, msg.twist.linear.y, msg.twist.angular.z) == (1.5, 2.5, -3.0)
    w = deserialize_message(
        wire.wrench_stamped("world").encode(SEC, NSEC, (7, 8, 9, 0, 0, 0)), WrenchStamped
    )
    assert (w.wrench.force.x, w.wrench.force.z, w.header.frame_id) == (7.0, 9.0, "world")
    assert codec.decode(serialize_message(msg))[2][:2] == (1.5, 2.5)


def test_odometry():
    codec = wire.OdometryCodec("world", "agent_12")
    data = codec.encode(SEC, NSEC, (0.5, -0.5, 0.0), (1.0, 2.0, 0.0))
    msg = deserialize_message(data, Odometry)
    assert (msg.header.frame_id, msg.child_frame_id) == ("world", "agent_12")
    assert (msg.pose.pose.position.x, msg.pose.pose.position.y) == (0.5, -0.5)
    assert msg.pose.pose.orientation.w == 1.0 and msg.twist.twist.linear.y == 2.0
    assert len(serialize_message(msg)) == len(data)
    position = data[codec.position_offset : codec.position_offset + 24]
    assert np.frombuffer(position, "<f8").tolist() == [0.5, -0.5, 0.0]
    assert codec.decode_position(serialize_message(msg)) == (SEC, NSEC, (0.5, -0.5, 0.0))


def test_float64_multi_array():
    codec = wire.Float64ArrayCodec(["stamp", "eta", "theta"], [1, 2, 3])
    msg = deserialize_message(codec.encode([1.5, 1, 2, 3, 4, 5]), Float64MultiArray)
    assert [d.label for d in msg.layout.dim] == ["stamp", "eta", "theta"]
    assert [d.size for d in msg.layout.dim] == [1, 2, 3] and list(msg.data) == [1.5, 1, 2, 3, 4, 5]
    ref = Float64MultiArray(data=[0.25] * 6)
    ref.layout.dim = [
        MultiArrayDimension(label=lab, size=s, stride=s)
        for lab, s in zip(["stamp", "eta", "theta"], [1, 2, 3])
    ]
    assert codec.decode(serialize_message(ref)) == (0.25,) * 6


@pytest.mark.parametrize(
    "labels",
    [["eta", "stamp"], ["eta", "theta", "xi_hat", "stamp"], ["theta_long_label", "x", "stamp"]],
)
def test_array_layout_reads_what_rclpy_writes(labels):
    """The bag reader unpacks controller states by the labels the message carries."""
    sizes = list(range(2, 2 + len(labels)))
    ref = Float64MultiArray(data=[float(v) for v in range(sum(sizes))])
    ref.layout.dim = [
        MultiArrayDimension(label=lab, size=s, stride=s) for lab, s in zip(labels, sizes)
    ]
    data = serialize_message(ref)
    got_labels, got_sizes, start = wire.array_layout(data)
    assert (got_labels, got_sizes) == (labels, sizes)
    assert np.frombuffer(data[start:], "<f8").tolist() == list(ref.data)


@pytest.mark.parametrize("text", ["", "name: run\n", "ünïcode: z*\n" * 50])
def test_string_message(text):
    data = wire.string_message(text)
    unpadded = serialize_message(String(data=text))
    assert data[: len(unpadded)] == unpadded and set(data[len(unpadded) :]) <= {0}
    assert len(data) % 4 == 0 and len(data) - len(unpadded) < 4
    assert deserialize_message(data, String).data == text


def test_stamps_read_from_what_rclpy_writes():
    """The stamp a recorder or view reads from the bytes of any step topic's message."""
    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = 7, 250_000_000
    odom = Odometry()
    odom.header.stamp.sec, odom.header.stamp.nanosec = 2**31 - 1, 999_999_999
    state = Float64MultiArray(data=[1.0, -2.0, 3.5])  # its stamp: the last double, in s
    assert wire.header_stamp_ns(serialize_message(clock)) == 7_250_000_000
    assert wire.header_stamp_ns(serialize_message(odom)) == (2**31 - 1) * 10**9 + 999_999_999
    assert wire.last_double_stamp_ns(memoryview(serialize_message(state))) == 3_500_000_000
    # by type, as the recorder and the view read them
    assert wire.stamp_reader("rosgraph_msgs/msg/Clock") is wire.header_stamp_ns
    assert wire.stamp_reader("std_msgs/msg/Float64MultiArray") is wire.last_double_stamp_ns
