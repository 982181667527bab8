"""The raw CDR readers against rclpy's own serialization of the same messages."""
import math

import pytest
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Imu, JointState

from navgrasp_common.cdr import (CdrError, clock_ns, header_frame_id, imu_gyro_z, joint_state,
                                 stamped_position)
from navgrasp_common.stamps import time_of


@pytest.mark.parametrize("frame", ["", "imu_link", "x" * 13])
def test_imu_gyro_z(frame):
    msg = Imu()
    msg.header.stamp, msg.header.frame_id = time_of(12_345_678_901), frame
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = 0.1, -0.2, 0.375
    msg.orientation_covariance[4] = 7.0
    assert imu_gyro_z(serialize_message(msg)) == (12_345_678_901, 0.375)


@pytest.mark.parametrize("names", [["FL", "FR", "BL", "BR", "lift_joint"], ["a"], []])
def test_joint_state(names):
    msg = JointState(name=names, position=[1.0] * len(names),
                     velocity=[0.5 * i - 1 for i in range(len(names))], effort=[2.0] * len(names))
    msg.header.stamp, msg.header.frame_id = time_of(3_000_000_007), "base"
    stamp, got_names, vel = joint_state(serialize_message(msg))
    assert stamp == 3_000_000_007 and [n.decode() for n in got_names] == names
    assert list(vel) == [0.5 * i - 1 for i in range(len(names))]


@pytest.mark.parametrize("frame", ["", "rgbd_camera_optical_frame", "caf\u00e9"])
def test_header_frame_id(frame):
    msg = CameraInfo(width=640, height=480)
    msg.header.stamp, msg.header.frame_id = time_of(7_000_000_123), frame
    assert header_frame_id(serialize_message(msg)) == frame


def test_truncated_or_foreign_bytes_raise():
    data = serialize_message(Imu())
    with pytest.raises(CdrError):
        imu_gyro_z(data[:40])
    with pytest.raises(CdrError):
        imu_gyro_z(b"\x00\x07" + data[2:])
    with pytest.raises(CdrError):
        header_frame_id(data[:14])
    msg = JointState(name=["FL"], velocity=[math.nan])
    assert math.isnan(joint_state(serialize_message(msg))[2][0])


@pytest.mark.parametrize("frame", ["", "map", "odom_frame"])
@pytest.mark.parametrize("msg_type", [PoseStamped, PoseWithCovarianceStamped, Odometry])
def test_stamped_position(frame, msg_type):
    msg = msg_type()
    msg.header.stamp, msg.header.frame_id = time_of(4_250_000_001), frame
    pose = msg.pose if msg_type is PoseStamped else msg.pose.pose
    pose.position.x, pose.position.y, pose.position.z = 1.25, -3.5, 0.0625
    pose.orientation.w = 0.5
    if msg_type is Odometry:
        msg.child_frame_id = "base_link_x"
    got = stamped_position(serialize_message(msg), child_frame=msg_type is Odometry)
    assert got == (4_250_000_001, frame, (1.25, -3.5, 0.0625))


def test_clock_ns():
    assert clock_ns(serialize_message(Clock(clock=time_of(19_990_000_000)))) == 19_990_000_000
    with pytest.raises(CdrError):
        clock_ns(serialize_message(Clock())[:8])
