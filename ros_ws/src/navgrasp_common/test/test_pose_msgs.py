"""map_pose_2d: pose messages in the map frame, and every reason one is refused."""
import math

import pytest
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped

from navgrasp_common.core.pose import Pose2D, tilt_of_quaternion
from navgrasp_common.core.semantic_map import Walls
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


WALLS = Walls(-5.0, 5.0, -5.0, 5.0)


def test_a_scaled_quaternion_gives_the_yaw_of_its_unit_version():
    """Issue 16 defect 4: a quaternion scaled by 2 (yaw 0.3) re-initialised at yaw 0.964."""
    msg = _with_covariance(qz=2 * math.sin(0.15), qw=2 * math.cos(0.15))
    assert map_pose_2d(msg.header, msg.pose.pose, WALLS).yaw == pytest.approx(0.3)


@pytest.mark.parametrize("x, y", [(50.0, 50.0), (5.01, 0.0), (0.0, -7.0)])
def test_outside_the_room_is_refused_where_the_room_is_known(x, y):
    msg = _with_covariance(x=x, y=y)
    with pytest.raises(PoseRejected, match="outside the room"):
        map_pose_2d(msg.header, msg.pose.pose, WALLS)
    assert map_pose_2d(msg.header, msg.pose.pose).x == x  # the room unknown: taken


def test_a_tilted_quaternion_is_not_a_planar_pose():
    msg = _with_covariance()
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = math.sin(0.5), 0.0, 0.0, math.cos(0.5)  # rolled 57 degrees
    with pytest.raises(PoseRejected, match="not a planar pose"):
        map_pose_2d(msg.header, msg.pose.pose)
    q.x, q.w = math.sin(0.02), math.cos(0.02)  # 2.3 degrees: a planar pose with a little noise
    assert map_pose_2d(msg.header, msg.pose.pose).yaw == pytest.approx(0.0, abs=1e-9)


def test_tilt_of_quaternion():
    assert tilt_of_quaternion(0.0, 0.0, math.sin(1.0), math.cos(1.0)) == pytest.approx(0.0)
    assert tilt_of_quaternion(0.0, 2 * math.sin(0.25), 0.0, 2 * math.cos(0.25)) == pytest.approx(0.5)
    assert tilt_of_quaternion(1.0, 0.0, 0.0, 0.0) == pytest.approx(math.pi)
