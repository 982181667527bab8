"""Pose messages -> the core's :class:`~navgrasp_common.core.pose.Pose2D`, checked once for
every node that takes a pose in the map (/initialpose, /localization/pose)."""
from __future__ import annotations

from .core.pose import DegenerateQuaternion, Pose2D, yaw_of_quaternion

MAP_FRAMES = ("map", "")  # an empty frame_id is taken as the map


class PoseRejected(ValueError):
    """Why a pose message was not taken: one line, for the node's warning."""


def map_pose_2d(header, pose) -> Pose2D:
    """The planar pose (x, y, yaw) of a geometry_msgs/Pose ``pose`` whose message has the
    std_msgs/Header ``header`` (``msg.header, msg.pose`` of a PoseStamped; ``msg.header,
    msg.pose.pose`` of a PoseWithCovarianceStamped). Raises :class:`PoseRejected` when the
    frame is not the map, the quaternion is degenerate (zero or non-finite) or the position
    is not finite."""
    if header.frame_id not in MAP_FRAMES:
        raise PoseRejected(f"frame '{header.frame_id}', only 'map' is known")
    q, pos = pose.orientation, pose.position
    try:
        yaw = yaw_of_quaternion(q.x, q.y, q.z, q.w)
    except DegenerateQuaternion as exc:
        raise PoseRejected(str(exc)) from None
    result = Pose2D(float(pos.x), float(pos.y), yaw)
    if not result.is_finite():
        raise PoseRejected("non-finite position")
    return result
