"""Planar pose maths shared by every package: angles, yaw <-> quaternion, SE(2) poses.

Pure Python + numpy. Frames and units follow REP 103 (metres, radians, x forward, y left,
yaw counter-clockwise about +z). Quaternions are (x, y, z, w), as in geometry_msgs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Tuple

import numpy as np

Quaternion = Tuple[float, float, float, float]  # x, y, z, w
MIN_QUATERNION_NORM = 1e-6  # a quaternion shorter than this has no orientation


class DegenerateQuaternion(ValueError):
    """A quaternion with a non-finite component, or too short to carry an orientation."""


def wrap_angle(a: float) -> float:
    """``a`` (rad) wrapped to [-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


def yaw_of_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Heading (rad) of a quaternion of any length: both atan2 arguments scale with its
    squared norm, so a scaled quaternion gives the yaw of its unit version. Raises
    :class:`DegenerateQuaternion` for a non-finite or (nearly) zero quaternion."""
    n2 = x * x + y * y + z * z + w * w
    if not math.isfinite(n2):
        raise DegenerateQuaternion(f"quaternion ({x}, {y}, {z}, {w}) is not finite")
    if n2 < MIN_QUATERNION_NORM ** 2:
        raise DegenerateQuaternion(f"quaternion ({x}, {y}, {z}, {w}) has norm {math.sqrt(n2):.3g}: "
                                   "no orientation")
    return math.atan2(2.0 * (w * z + x * y), n2 - 2.0 * (y * y + z * z))


def tilt_of_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Angle (rad, 0 to pi) between the rotated frame's z axis and the parent's: 0 for a
    pure yaw, of a quaternion of any (non-zero, finite) length."""
    n2 = x * x + y * y + z * z + w * w
    cos_tilt = 1.0 - 2.0 * (x * x + y * y) / n2  # R[2][2] of the normalised quaternion
    return math.acos(max(-1.0, min(1.0, cos_tilt)))


def quaternion_of_yaw(yaw: float) -> Quaternion:
    """Unit quaternion (x, y, z, w) of a rotation by ``yaw`` (rad) about +z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position (m) and heading (rad) of a frame in its parent."""
    x: float
    y: float
    yaw: float

    def compose(self, other: "Pose2D") -> "Pose2D":
        """``self * other``: ``other`` (given in this frame) expressed in the parent."""
        px, py = self.apply(other.x, other.y)
        return Pose2D(px, py, wrap_angle(self.yaw + other.yaw))

    def inverse(self) -> "Pose2D":
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(-(c * self.x + s * self.y), s * self.x - c * self.y, -self.yaw)

    def apply(self, x: float, y: float) -> Tuple[float, float]:
        """A point given in this frame, in the parent frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (self.x + c * x - s * y, self.y + s * x + c * y)

    def to_local(self, x: float, y: float) -> Tuple[float, float]:
        """A point given in the parent frame, in this frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = x - self.x, y - self.y
        return (c * dx + s * dy, -s * dx + c * dy)

    def apply_points(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) points in this frame -> (N, 2) in the parent frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        p = np.asarray(points, dtype=float)
        return np.stack([self.x + c * p[:, 0] - s * p[:, 1], self.y + s * p[:, 0] + c * p[:, 1]], axis=1)

    def distance_to(self, other: "Pose2D") -> float:
        return math.hypot(other.x - self.x, other.y - self.y)

    def heading_error_to(self, other: "Pose2D") -> float:
        """Signed heading difference other.yaw - self.yaw (rad), wrapped."""
        return wrap_angle(other.yaw - self.yaw)

    def is_finite(self) -> bool:
        return all(math.isfinite(v) for v in (self.x, self.y, self.yaw))


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """3 x 3 rotation of URDF roll-pitch-yaw (rad): Rz(yaw) @ Ry(pitch) @ Rx(roll), fixed axes."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def planar_pose_matrix(x: float, y: float, yaw: float) -> np.ndarray:
    """4 x 4 homogeneous transform of a planar pose (z = 0, roll = pitch = 0)."""
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[0, 0], T[0, 1], T[1, 0], T[1, 1] = c, -s, s, c
    T[0, 3], T[1, 3] = x, y
    return T
