"""Pose messages -> the core's :class:`~navgrasp_common.core.pose.Pose2D`, checked once for
every node that takes a pose in the map (/initialpose, /localization/pose, goals)."""
from __future__ import annotations

import math
from typing import Optional

from .core.pose import DegenerateQuaternion, Pose2D, tilt_of_quaternion, yaw_of_quaternion
from .core.semantic_map import Walls

MAP_FRAMES = ("map", "")  # an empty frame_id is taken as the map
MAX_TILT_RAD = math.radians(10.0)  # a planar pose's z axis is within this of the map's


class PoseRejected(ValueError):
    """Why a pose message was not taken: one line, for the node's warning."""


def map_pose_2d(header, pose, walls: Optional[Walls] = None) -> Pose2D:
    """The planar pose (x, y, yaw) of a geometry_msgs/Pose ``pose`` whose message has the
    std_msgs/Header ``header`` (``msg.header, msg.pose`` of a PoseStamped; ``msg.header,
    msg.pose.pose`` of a PoseWithCovarianceStamped). Raises :class:`PoseRejected` when the
    frame is not the map, or for any reason of :func:`planar_pose_2d`."""
    if header.frame_id not in MAP_FRAMES:
        raise PoseRejected(f"frame '{header.frame_id}', only 'map' is known")
    return planar_pose_2d(pose, walls)


def planar_pose_2d(pose, walls: Optional[Walls] = None) -> Pose2D:
    """The planar pose of a geometry_msgs/Pose (its frame already checked). Raises
    :class:`PoseRejected` when the quaternion is degenerate (zero or non-finite; any
    other length is normalised), tilted more than ``MAX_TILT_RAD`` (not a planar pose),
    the position is not finite, or, where the room is known (``walls``), outside it."""
    q, pos = pose.orientation, pose.position
    try:
        yaw = yaw_of_quaternion(q.x, q.y, q.z, q.w)
    except DegenerateQuaternion as exc:
        raise PoseRejected(str(exc)) from None
    tilt = tilt_of_quaternion(q.x, q.y, q.z, q.w)
    if tilt > MAX_TILT_RAD:
        raise PoseRejected(f"quaternion ({q.x}, {q.y}, {q.z}, {q.w}) tilts {math.degrees(tilt):.1f} deg "
                           f"from the floor plane (at most {math.degrees(MAX_TILT_RAD):.0f}): not a planar pose")
    result = Pose2D(float(pos.x), float(pos.y), yaw)
    if not result.is_finite():
        raise PoseRejected("non-finite position")
    if walls is not None and not walls.contains(result.x, result.y):
        raise PoseRejected(f"position ({result.x:.2f}, {result.y:.2f}) m is outside the room "
                           f"(x {walls.x_min:g} to {walls.x_max:g}, y {walls.y_min:g} to {walls.y_max:g} m)")
    return result
