"""Pinhole back-projection and rigid transforms (pure numpy).

Frames: the camera *optical* frame is z forward, x right, y down (REP 103/105); points
are metres. A transform ``T_a_b`` is a 4x4 homogeneous matrix that maps coordinates in
frame ``b`` to frame ``a`` (``p_a = T_a_b @ p_b``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

from .errors import InvalidInputError

RIGID_TOLERANCE = 1e-3  # |R^T R - I| element bound accepted as a rotation (unitless)

# Columns are the optical frame's axes expressed in the camera *link* frame
# (x forward, y left, z up): z_opt = x_link, x_opt = -y_link, y_opt = -z_link.
R_LINK_OPTICAL = np.array([[0.0, 0.0, 1.0],
                           [-1.0, 0.0, 0.0],
                           [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels (ROS convention: pixel centres at integer coordinates)."""
    fx: float  # px, focal length along image x
    fy: float  # px, focal length along image y
    cx: float  # px, principal point column
    cy: float  # px, principal point row
    width: int  # px, image columns
    height: int  # px, image rows

    @classmethod
    def from_k(cls, k: Sequence[float], width: int, height: int) -> "CameraIntrinsics":
        """From a camera_info ``K`` (9 row-major values or a 3x3 array) and the image size."""
        kk = np.asarray(k, dtype=float).reshape(-1)
        if kk.size != 9:
            raise InvalidInputError(f"K must have 9 elements, got {kk.size}")
        intr = cls(float(kk[0]), float(kk[4]), float(kk[2]), float(kk[5]), int(width), int(height))
        intr.validate()
        return intr

    def validate(self) -> None:
        """Raise :class:`InvalidInputError` unless focal lengths and size are positive and finite."""
        vals = (self.fx, self.fy, self.cx, self.cy)
        if not all(np.isfinite(v) for v in vals) or self.fx <= 0 or self.fy <= 0:
            raise InvalidInputError(f"invalid intrinsics {vals}: need finite, positive fx, fy")
        if self.width <= 0 or self.height <= 0:
            raise InvalidInputError(f"invalid image size {self.width}x{self.height}")


def make_transform(rotation: np.ndarray, translation: Sequence[float]) -> np.ndarray:
    """4x4 homogeneous transform from a 3x3 rotation and a translation (m)."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(rotation, dtype=float)
    T[:3, 3] = np.asarray(translation, dtype=float).reshape(3)
    return T


def invert_transform(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform (``T_b_a`` from ``T_a_b``)."""
    R, t = T[:3, :3], T[:3, 3]
    return make_transform(R.T, -R.T @ t)


def quaternion_to_matrix(q_xyzw: Sequence[float]) -> np.ndarray:
    """3x3 rotation from a quaternion (x, y, z, w); it is normalised first."""
    x, y, z, w = np.asarray(q_xyzw, dtype=float) / np.linalg.norm(q_xyzw)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def camera_link_to_optical(T_map_link: np.ndarray) -> np.ndarray:
    """``T_map_optical`` from the pose of the camera link (x forward, z up) in map."""
    T = np.array(T_map_link, dtype=float)
    T[:3, :3] = T[:3, :3] @ R_LINK_OPTICAL
    return T


def validate_transform(T: np.ndarray, name: str = "T_map_camera") -> np.ndarray:
    """The transform as a float64 4x4 array; raises :class:`InvalidInputError` if not rigid."""
    arr = np.asarray(T, dtype=float) if T is not None else None
    if arr is None or arr.shape != (4, 4):
        raise InvalidInputError(f"{name} must be a 4x4 array, got "
                                f"{None if arr is None else arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} has non-finite entries")
    R = arr[:3, :3]
    if (np.abs(R.T @ R - np.eye(3)).max() > RIGID_TOLERANCE
            or abs(np.linalg.det(R) - 1.0) > RIGID_TOLERANCE
            or np.abs(arr[3] - (0.0, 0.0, 0.0, 1.0)).max() > RIGID_TOLERANCE):
        raise InvalidInputError(f"{name} is not a rigid transform")
    return arr


def transform_points(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4x4 transform to an (N, 3) array of points; returns (N, 3) float64."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    return pts @ T[:3, :3].T + T[:3, 3]


def project_points(points_cam: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    """Optical-frame points (N, 3) -> pixel coordinates (N, 2) as (col, row); points must
    lie in front of the camera (z > 0)."""
    p = np.asarray(points_cam, dtype=float)
    return np.stack([intrinsics.fx * p[:, 0] / p[:, 2] + intrinsics.cx,
                     intrinsics.fy * p[:, 1] / p[:, 2] + intrinsics.cy], axis=1)


def valid_depth(depth: np.ndarray, min_depth: float, max_depth: float) -> np.ndarray:
    """Boolean image: depth finite and within [min_depth, max_depth] (m)."""
    with np.errstate(invalid="ignore"):
        return np.isfinite(depth) & (depth >= min_depth) & (depth <= max_depth)


def backproject(depth: np.ndarray, mask: Optional[np.ndarray], intrinsics: CameraIntrinsics,
                min_depth: float = 0.0, max_depth: float = np.inf,
                max_points: Optional[int] = None,
                rng: Optional[np.random.Generator] = None) -> Tuple[np.ndarray, np.ndarray]:
    """3-D points (m, optical frame) of the masked pixels with usable depth.

    ``depth`` is metres along the optical axis (REP 118); pixels whose depth is NaN,
    +-inf or outside [min_depth, max_depth] are skipped. ``mask`` (bool or uint8, same
    size; None = every pixel) selects pixels. When ``max_points`` is given and more
    pixels qualify, a uniform random subset of that size is drawn with ``rng`` (required
    then). Returns ``(points, pixels)``: points (N, 3) float64 and pixels (N, 2) int as
    (row, col) of each point.
    """
    if mask is None:
        sel = valid_depth(depth, min_depth, max_depth)
    else:
        sel = (mask != 0) & valid_depth(depth, min_depth, max_depth)
    rows, cols = np.nonzero(sel)
    return backproject_pixels(depth, rows, cols, intrinsics, max_points, rng)


def backproject_pixels(depth: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                       intrinsics: CameraIntrinsics, max_points: Optional[int] = None,
                       rng: Optional[np.random.Generator] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Points (N, 3) m in the optical frame and pixels (N, 2) (row, col) of the given
    pixels, whose depth the caller has already checked; subsampled as in
    :func:`backproject`."""
    if max_points is not None and rows.size > max_points:
        if rng is None:
            raise ValueError("backproject: max_points needs an rng")
        keep = rng.choice(rows.size, size=max_points, replace=False)
        keep.sort()
        rows, cols = rows[keep], cols[keep]
    z = depth[rows, cols].astype(np.float64)
    x = (cols - intrinsics.cx) / intrinsics.fx * z
    y = (rows - intrinsics.cy) / intrinsics.fy * z
    return np.stack([x, y, z], axis=1), np.stack([rows, cols], axis=1)
