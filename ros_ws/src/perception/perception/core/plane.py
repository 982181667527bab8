"""RANSAC plane fit with least-squares refinement (pure numpy).

Used for the table top. The caller chooses the points: the pipeline passes the
points of the table-coloured pixels (see :mod:`perception.core.pipeline`), so the floor,
walls and cubes never compete with the table. Candidate planes whose normal is tilted
more than ``max_tilt_deg`` from ``up`` are rejected, which keeps the table's vertical
edge face and legs from winning when the top is seen at a grazing angle.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

DEGENERATE_NORM = 1e-9  # |cross product| (m^2) below which three samples are collinear


@dataclass(frozen=True)
class PlaneParams:
    iterations: int = 500  # RANSAC hypotheses
    inlier_threshold_m: float = 0.02  # point-to-plane distance counted as inlier (m)
    min_inlier_ratio: float = 0.2  # fraction of the points the best plane must explain
    min_points: int = 30  # fewer input points: no plane
    score_sample_size: int = 300  # points used to score hypotheses (all are used to refine)
    max_tilt_deg: float = 5.0  # normal must be within this of `up` (deg); 180 disables. The table
    # is level: 15 let through fits 12 deg off (edge and side-face pixels), 5 keeps 1204 of 1207
    refine_rounds: int = 2  # least-squares refit / re-select rounds on the inliers
    seed: int = 0  # seeds the Generator the pipeline passes per frame


@dataclass
class Plane:
    """Plane ``normal . p + offset = 0`` (map frame, m).

    ``normal`` is a unit vector oriented so that ``normal . up >= 0``; for a horizontal
    plane ``-offset`` is its height. ``inliers`` is a boolean mask over the input points,
    ``rms_m`` the RMS point-to-plane distance of those inliers (m), ``centroid`` (3,) m
    the inliers' mean (a point on the plane, in the middle of what was seen).
    """
    normal: np.ndarray
    offset: float
    inliers: np.ndarray
    rms_m: float
    centroid: np.ndarray

    @property
    def height(self) -> float:
        """z (m) of the plane at its inliers' centroid: the table height where it was seen."""
        return self.height_at(self.centroid[0], self.centroid[1])

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Height (m) of each (N, 3) point above the plane along its normal."""
        return np.asarray(points, dtype=float) @ self.normal + self.offset

    def height_at(self, x: float, y: float) -> float:
        """z (m) of the plane above map point (x, y); NaN for a vertical plane."""
        n = self.normal
        if abs(n[2]) < DEGENERATE_NORM:
            return float("nan")
        return float(-(self.offset + n[0] * x + n[1] * y) / n[2])

    def tilt_deg(self, up: Sequence[float] = (0.0, 0.0, 1.0)) -> float:
        """Angle (deg) between the normal and ``up``."""
        u = np.asarray(up, dtype=float)
        c = float(np.clip(self.normal @ u / np.linalg.norm(u), -1.0, 1.0))
        return math.degrees(math.acos(c))


def _lsq_plane(points: np.ndarray, up: np.ndarray):
    """Total-least-squares plane through (N, 3) points: (unit normal towards up, offset)."""
    centroid = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centroid, full_matrices=False)
    n = vt[2]
    if n @ up < 0:
        n = -n
    return n, -float(n @ centroid)


def fit_plane_ransac(points: np.ndarray, params: PlaneParams, rng: np.random.Generator,
                     up: Sequence[float] = (0.0, 0.0, 1.0)) -> Optional[Plane]:
    """Best plane through ``points`` (N, 3) m, or None.

    All ``params.iterations`` hypotheses are built from random point triples drawn with
    ``rng`` and scored at once on a random subset of ``score_sample_size`` points; the
    winner (most inliers within ``inlier_threshold_m``, tilt gate passed) is refined by
    total least squares on its inliers among *all* points. Returns None when there are
    fewer than ``min_points`` points, no hypothesis passes the tilt gate, or the refined
    plane explains less than ``min_inlier_ratio`` of the points.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    n_pts = pts.shape[0]
    if n_pts < max(3, params.min_points):
        return None
    up_v = np.asarray(up, dtype=float)
    up_v = up_v / np.linalg.norm(up_v)
    triples = rng.integers(0, n_pts, size=(params.iterations, 3))
    a, b, c = pts[triples[:, 0]], pts[triples[:, 1]], pts[triples[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > DEGENERATE_NORM
    normals = normals[ok] / norms[ok, None]
    a = a[ok]
    flip = normals @ up_v < 0
    normals[flip] *= -1.0
    ok_tilt = normals @ up_v >= math.cos(math.radians(params.max_tilt_deg))
    normals, a = normals[ok_tilt], a[ok_tilt]
    if normals.shape[0] == 0:
        return None
    offsets = -np.einsum("ij,ij->i", normals, a)
    if n_pts > params.score_sample_size:
        score_pts = pts[rng.choice(n_pts, size=params.score_sample_size, replace=False)]
    else:
        score_pts = pts
    dist = np.abs(score_pts @ normals.T + offsets)  # (M, K) m
    counts = np.count_nonzero(dist < params.inlier_threshold_m, axis=0)
    best = int(np.argmax(counts))
    n, d = normals[best], float(offsets[best])
    inliers = np.abs(pts @ n + d) < params.inlier_threshold_m
    for _ in range(params.refine_rounds):
        if np.count_nonzero(inliers) < 3:
            return None
        n, d = _lsq_plane(pts[inliers], up_v)
        inliers = np.abs(pts @ n + d) < params.inlier_threshold_m
    n_in = int(np.count_nonzero(inliers))
    if n_in < params.min_inlier_ratio * n_pts or n_in < 3:
        return None
    if n @ up_v < math.cos(math.radians(params.max_tilt_deg)):
        return None
    rms = float(np.sqrt(np.mean((pts[inliers] @ n + d) ** 2)))
    centroid = pts[inliers].mean(axis=0)
    return Plane(normal=n, offset=d, inliers=inliers, rms_m=rms, centroid=centroid)
