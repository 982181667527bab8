"""The CDR reader of the Imu's linear acceleration against rclpy's serialization."""
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu

from navgrasp_common.cdr import CdrError, imu_linear_acceleration
from navgrasp_common.stamps import time_of


@pytest.mark.parametrize("frame", ["", "imu_link", "x" * 13, "abcdefg"])
def test_imu_linear_acceleration(frame):
    msg = Imu()
    msg.header.stamp, msg.header.frame_id = time_of(12_345_678_901), frame
    msg.angular_velocity.z = 0.375
    msg.angular_velocity_covariance[8] = 3.0
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = 1.7, -0.25, 9.66
    assert imu_linear_acceleration(serialize_message(msg)) == (1.7, -0.25, 9.66)


def test_truncated_imu_raises():
    with pytest.raises(CdrError):
        imu_linear_acceleration(serialize_message(Imu())[:-(9 * 8 + 8)])  # into the acceleration
