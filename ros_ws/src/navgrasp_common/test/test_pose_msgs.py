"""map_pose_2d: pose messages in the map frame, and every reason one is refused."""
import math

import pytest
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped

from navgrasp_common.core.pose import Pose2D
from navgrasp_common.pose_msgs import PoseRejected, map_pose_2d


def _with_covariance(frame="map", x=1.5, y=-2.0, qz=math.sin(0.3), qw=math.cos(0.3)):
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = frame
    p = msg.pose.pose
    p.position.x, p.position.y, p.orientation.z, p.orientation.w = x, y, qz, qw
    return msg


@pytest.mark.parametrize("frame", ["map", ""])
def test_a_map_pose_becomes_a_pose2d(frame):
    msg = _with_covariance(frame)
    pose = map_pose_2d(msg.header, msg.pose.pose)
    assert isinstance(pose, Pose2D)
    assert (pose.x, pose.y) == (1.5, -2.0) and pose.yaw == pytest.approx(0.6)


def test_a_pose_stamped_too():
    msg = PoseStamped()
    msg.header.frame_id = "map"
    msg.pose.position.x, msg.pose.orientation.w = 0.25, 1.0
    assert map_pose_2d(msg.header, msg.pose) == Pose2D(0.25, 0.0, 0.0)


@pytest.mark.parametrize("msg, reason", [
    (_with_covariance("odom"), "frame 'odom'"),
    (_with_covariance(qz=0.0, qw=0.0), "quaternion"),
    (_with_covariance(qz=math.nan), "quaternion"),
    (_with_covariance(x=math.inf), "non-finite position"),
], ids=["frame", "zero_quaternion", "nan_quaternion", "inf_position"])
def test_refused_with_the_reason(msg, reason):
    with pytest.raises(PoseRejected, match=reason):
        map_pose_2d(msg.header, msg.pose.pose)
