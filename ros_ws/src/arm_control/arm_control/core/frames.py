"""map <-> base_link for a planar base pose (the base stands on the floor, z is shared).

Pure numpy. ``base`` is base_link's pose in map (x m, y m, yaw rad), e.g. from
/localization/pose. Points and vectors are (3,) or (N, 3) arrays in metres.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from navgrasp_common.core.pose import Pose2D


def _rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def base_to_map_matrix(base: Pose2D) -> np.ndarray:
    """4 x 4 T_map_base."""
    T = np.eye(4)
    T[:3, :3] = _rot(base.yaw)
    T[:2, 3] = (base.x, base.y)
    return T


def map_to_base_point(base: Pose2D, xyz: Sequence[float] | np.ndarray) -> np.ndarray:
    """Map point(s) -> base_link."""
    p = np.asarray(xyz, dtype=float)
    d = p - np.array([base.x, base.y, 0.0])
    return d @ _rot(base.yaw)  # R^T d, row-wise


def base_to_map_point(base: Pose2D, xyz: Sequence[float] | np.ndarray) -> np.ndarray:
    """base_link point(s) -> map."""
    p = np.asarray(xyz, dtype=float)
    return p @ _rot(base.yaw).T + np.array([base.x, base.y, 0.0])


def map_to_base_vector(base: Pose2D, v: Sequence[float] | np.ndarray) -> np.ndarray:
    return np.asarray(v, dtype=float) @ _rot(base.yaw)


def base_to_map_vector(base: Pose2D, v: Sequence[float] | np.ndarray) -> np.ndarray:
    return np.asarray(v, dtype=float) @ _rot(base.yaw).T


def quaternion_of_matrix(R: np.ndarray) -> tuple:
    """Unit quaternion (x, y, z, w) of a 3 x 3 rotation (geometry_msgs order)."""
    m = np.asarray(R, dtype=float)
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return (x / n, y / n, z / n, w / n)


def matrix_of_quaternion(q: Sequence[float]) -> np.ndarray:
    """3 x 3 rotation of a quaternion (x, y, z, w) of any non-zero length."""
    x, y, z, w = (float(v) for v in q)
    n = x * x + y * y + z * z + w * w
    if not math.isfinite(n) or n < 1e-12:
        raise ValueError(f"quaternion ({x}, {y}, {z}, {w}) has no orientation")
    s = 2.0 / n
    return np.array([[1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
                     [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
                     [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)]])
