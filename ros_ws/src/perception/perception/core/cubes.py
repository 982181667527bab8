"""Cube centre (x, y) and yaw from the visible faces' points, with the known size.

Only the faces towards the camera are seen (a side or two and the top), so the centroid
of the points is biased towards the camera by up to half the cube's size. The fit
places a cube of the *known* edge length, resting on the floor, so that its surface
explains the measured ranges along each pixel's viewing ray (residual: measured minus
predicted range, m; a ray that misses the model contributes the signed distance of its
measured point to the box). Parameters are (x, y, yaw); yaw is reported in
[-pi/4, pi/4) because a cube looks the same every quarter turn.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, List, Optional, Tuple

import cv2
import numpy as np
from navgrasp_common.core.pose import planar_pose_matrix

from .fitting import FitParams, FitResult, robust_fit
from .geometry import CameraIntrinsics, invert_transform, project_points, transform_points
from .segmentation import Blob

QUARTER_TURN = math.pi / 2.0  # rad
PARALLEL_EPS = 1e-9  # ray direction component treated as zero (unit vector units)
SIDE_FACE_FRACTION = 0.8  # points below this fraction of the size are side-face points (yaw guess)
START_PUSH_FRACTION = 0.5  # start the fit this fraction of the half size behind the centroid
EXTENT_PERCENTILES = (5.0, 95.0)  # vertical spread measured between these percentiles (%)
MIN_NORM = 1e-9  # guard for normalising a zero-length view direction (m)
MIN_CORNER_DEPTH_M = 0.05  # a fitted cube with a corner nearer the camera than this is not drawn (m)
UNIT_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


@dataclass(frozen=True)
class CubeParams:
    size_m: float = 0.4  # known edge length (m)
    floor_z_m: float = 0.0  # the cubes rest on this height in map (m)
    min_pixels: int = 40  # blob pixels needed (px)
    min_points: int = 25  # points with valid depth needed
    max_points: int = 1000  # points used by the fit (random subset beyond); 200 measured
    # 4.9 cm p95 / 12 cm fused max over the benchmark's cubes, 1000: 3.2 / 3.2 cm, same speed
    min_vertical_extent_m: float = 0.06  # 5-95 % z spread of the points (m); a cube face is tall
    max_top_margin_m: float = 0.15  # 95th percentile z at most size + this (m)
    merge_radius_m: float = 0.6  # blobs of one colour within this of the largest are merged (m)
    max_range_m: float = 3.0  # cubes seen farther (camera to points' centroid, horizontally) are
    # not reported: depth noise grows with range squared, and beyond 3 m the fit drifts (m)
    edge_margin_px: int = 1  # a blob within this of the image's left or right edge is cut (px)
    max_lowest_point_fraction: float = 0.5  # the lowest points (5th percentile) must be below this
    # fraction of the size: a cube seen only over something (the table) slides (m/m)
    max_refine_shift_m: float = 0.5  # fitted centre at most this far from the raw centroid (m)
    min_silhouette_iou: float = 0.7  # the fitted cube drawn into the image must overlap the
    # blob this well (intersection over union): a cube partly hidden behind something nearer,
    # or fitted with the wrong yaw, does not (measured: 5.8 cm off, yaw 70 deg off)
    covariance_floor_m: float = 0.01  # std dev added in quadrature to x and y (m)
    max_position_std_m: float = 0.1  # a fit this uncertain in x or y (visible faces do not pin
    # the cube down, e.g. only a sliver of its top above the table) is not reported (m)
    fit: FitParams = field(default_factory=lambda: FitParams(iterations=20, min_sigma=0.005))


@dataclass
class CubeDetection:
    """One cube in map coordinates.

    ``color``: colour name; ``position``: (3,) m, the cube's centre; ``yaw``: rad in
    [-pi/4, pi/4); ``raw_centroid``: (3,) m mean of the visible points; ``covariance``:
    (2, 2) m^2 of (x, y); ``yaw_std``: rad; ``n_points``; ``pixel_count``;
    ``residual_sigma_m``: robust std dev of the range residuals (m);
    ``silhouette_iou``: overlap of the fitted cube with its blob in the image (NaN when
    not measured).
    """
    color: str
    position: np.ndarray
    yaw: float
    raw_centroid: np.ndarray
    covariance: np.ndarray
    yaw_std: float
    n_points: int
    pixel_count: int
    residual_sigma_m: float
    silhouette_iou: float = float("nan")


@dataclass
class CubeRejection:
    color: str
    reason: str
    pixel_count: int


def wrap_quarter(yaw: float) -> float:
    """Yaw (rad) folded into [-pi/4, pi/4)."""
    return (yaw + QUARTER_TURN / 2.0) % QUARTER_TURN - QUARTER_TURN / 2.0


def box_range_residuals(theta: np.ndarray, origin: np.ndarray, rays: np.ndarray,
                        ranges: np.ndarray, points: np.ndarray, z_centre: float,
                        half: float) -> Tuple[np.ndarray, np.ndarray]:
    """Residuals (N,) m and Jacobian (N, 3) w.r.t. (x, y, yaw) of an axis-``yaw`` cube
    of half edge ``half`` centred at (x, y, z_centre). Inputs as in
    :func:`perception.core.target.cylinder_range_residuals`."""
    x, y, yaw = float(theta[0]), float(theta[1]), float(theta[2])
    c, s = math.cos(yaw), math.sin(yaw)
    # into the box frame: v_b = R(yaw)^T v
    ox, oy = origin[0] - x, origin[1] - y
    obx, oby, obz = c * ox + s * oy, -s * ox + c * oy, origin[2] - z_centre
    ux, uy, uz = rays[:, 0], rays[:, 1], rays[:, 2]
    ubx, uby = c * ux + s * uy, -s * ux + c * uy
    n = rays.shape[0]
    r = np.empty(n)
    J = np.zeros((n, 3))
    # slab test, per axis: entry (t_lo) and exit (t_hi) parameters
    t_near = np.full(n, -np.inf)
    t_far = np.full(n, np.inf)
    entry_axis = np.zeros(n, dtype=np.int8)
    for k, (o_k, u_k) in enumerate(((obx, ubx), (oby, uby), (obz, uz))):
        u_safe = np.where(np.abs(u_k) < PARALLEL_EPS, PARALLEL_EPS, u_k)
        ta = (-half - o_k) / u_safe
        tb = (half - o_k) / u_safe
        lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
        later = lo > t_near
        entry_axis[later] = k
        t_near = np.where(later, lo, t_near)
        t_far = np.minimum(t_far, hi)
    hit = (t_near <= t_far) & (t_near > 0.0)
    # hits: t = (b - o_k) / u_k  =>  dr/dtheta = (do_k + t du_k) / u_k
    hx, hy = hit & (entry_axis == 0), hit & (entry_axis == 1)
    hz = hit & (entry_axis == 2)
    r[hit] = ranges[hit] - t_near[hit]
    for mask, o_other, u_main, u_other, sign, dxy in (
            (hx, oby, ubx, uby, 1.0, (-c, -s)), (hy, obx, uby, ubx, -1.0, (s, -c))):
        if not mask.any():
            continue
        um, t = u_main[mask], t_near[mask]
        J[mask, 0] = dxy[0] / um
        J[mask, 1] = dxy[1] / um
        J[mask, 2] = sign * (o_other + t * u_other[mask]) / um
    del hz  # the top face's range does not depend on (x, y, yaw)
    miss = ~hit
    if miss.any():
        px, py = points[miss, 0] - x, points[miss, 1] - y
        pb = np.stack([c * px + s * py, -s * px + c * py, points[miss, 2] - z_centre], axis=1)
        q = np.abs(pb) - half
        qpos = np.maximum(q, 0.0)
        out = np.sqrt((qpos ** 2).sum(axis=1))
        r[miss] = out + np.minimum(q.max(axis=1), 0.0)
        g = qpos / np.where(out > 0.0, out, 1.0)[:, None]
        inside = out <= 0.0
        if inside.any():
            g[inside, np.argmax(q[inside], axis=1)] = 1.0
        g *= np.sign(pb)
        # d pb / d(x, y, yaw) for the x and y components of pb
        J[miss, 0] = -c * g[:, 0] + s * g[:, 1]
        J[miss, 1] = -s * g[:, 0] - c * g[:, 1]
        J[miss, 2] = pb[:, 1] * g[:, 0] - pb[:, 0] * g[:, 1]
    return r, J


def _initial_yaws(points: np.ndarray, size: float) -> List[float]:
    """Two yaw guesses (rad): the principal direction of the side-face points' horizontal
    projection (one face seen) and that plus 45 deg (two faces seen, an L)."""
    side = points[points[:, 2] < SIDE_FACE_FRACTION * size]
    if side.shape[0] < 3:
        side = points
    xy = side[:, :2] - side[:, :2].mean(axis=0)
    _, _, vt = np.linalg.svd(xy, full_matrices=False)
    yaw = math.atan2(vt[0, 1], vt[0, 0])
    return [wrap_quarter(yaw), wrap_quarter(yaw + math.pi / 4.0)]


def fit_cube(points: np.ndarray, origin: np.ndarray, params: CubeParams) -> List[FitResult]:
    """(x, y, yaw) of the known cube resting on the floor that explains the points seen
    from ``origin`` (map frame, m): one fit per yaw start, best range cost first."""
    pts = np.asarray(points, dtype=float)
    origin = np.asarray(origin, dtype=float)
    d = pts - origin
    ranges = np.linalg.norm(d, axis=1)
    rays = d / ranges[:, None]
    half = params.size_m / 2.0
    z_c = params.floor_z_m + half
    centroid = pts.mean(axis=0)
    view = centroid[:2] - origin[:2]
    view /= max(np.linalg.norm(view), MIN_NORM)
    start_xy = centroid[:2] + START_PUSH_FRACTION * half * view

    def model(theta):
        return box_range_residuals(theta, origin, rays, ranges, pts, z_c, half)

    fits = [robust_fit(model, np.array([start_xy[0], start_xy[1], yaw0]), params.fit)
            for yaw0 in _initial_yaws(pts, params.size_m)]
    return sorted(fits, key=lambda f: f.cost)


def cube_corners(theta: np.ndarray, params: CubeParams) -> np.ndarray:
    """The 8 corners (8, 3) in map of the cube at (x, y, yaw) resting on the floor."""
    half = params.size_m / 2.0
    T = planar_pose_matrix(*(float(v) for v in theta[:3]))
    return transform_points(T, half * UNIT_CORNERS + np.array([0.0, 0.0, params.floor_z_m + half]))


def silhouette_iou(theta: np.ndarray, blob_mask: np.ndarray, T_map_camera: np.ndarray,
                   intrinsics: CameraIntrinsics, params: CubeParams) -> float:
    """Intersection over union of ``blob_mask`` (H, W bool) and the cube at ``theta``
    drawn into the image (the convex hull of its projected corners); 0 when a corner is
    behind the camera."""
    corners = transform_points(invert_transform(T_map_camera), cube_corners(theta, params))
    if corners[:, 2].min() < MIN_CORNER_DEPTH_M:
        return 0.0
    px = np.round(project_points(corners, intrinsics)).astype(np.int32)
    drawn = np.zeros(blob_mask.shape, np.uint8)
    cv2.fillConvexPoly(drawn, cv2.convexHull(px), 1)
    drawn = drawn.astype(bool)
    union = np.count_nonzero(drawn | blob_mask)
    return np.count_nonzero(drawn & blob_mask) / union if union else 0.0


def estimate_cube(color: str, points: np.ndarray, pixel_count: int, origin: np.ndarray,
                  params: CubeParams, rng: np.random.Generator, cut_by_edge: bool = False,
                  cut_at_bottom: bool = False,
                  silhouette: Optional[Callable[[np.ndarray], float]] = None):
    """:class:`CubeDetection` from one colour's map-frame points (N, 3), or a
    :class:`CubeRejection` naming the failed gate. ``cut_by_edge``: the blob touches the
    image's left or right edge, so how far the cube extends sideways is unknown (a fit
    of the known size may then slide along the face: up to 30 cm measured).
    ``cut_at_bottom``: it touches the bottom edge, so its lower part is out of the image
    rather than hidden, and the lowest-point gate does not apply. ``silhouette(theta)``:
    how well the cube at ``theta`` covers the blob in the image (:func:`silhouette_iou`);
    given, it picks between the yaw starts (whose range costs differ little when the
    depth is noisy) and gates the result."""
    n = points.shape[0]
    if pixel_count < params.min_pixels:
        return CubeRejection(color, "too few pixels", pixel_count)
    if n < params.min_points:
        return CubeRejection(color, "too few depth points", pixel_count)
    if cut_by_edge:
        return CubeRejection(color, "cut by the image's side edge", pixel_count)
    if np.linalg.norm(points[:, :2].mean(axis=0) - np.asarray(origin)[:2]) > params.max_range_m:
        return CubeRejection(color, "farther than max_range_m", pixel_count)
    z5, z95 = np.percentile(points[:, 2] - params.floor_z_m, EXTENT_PERCENTILES)
    if z95 - z5 < params.min_vertical_extent_m:
        return CubeRejection(color, "too flat for a cube face", pixel_count)
    if z95 > params.size_m + params.max_top_margin_m:
        return CubeRejection(color, "too high for a cube on the floor", pixel_count)
    if not cut_at_bottom and z5 > params.max_lowest_point_fraction * params.size_m:
        return CubeRejection(color, "only its top is in sight", pixel_count)
    if n > params.max_points:
        fit_pts = points[rng.choice(n, size=params.max_points, replace=False)]
    else:
        fit_pts = points
    fits = fit_cube(fit_pts, origin, params)
    fit, iou = fits[0], float("nan")
    if silhouette is not None:
        ious = [silhouette(f.theta) for f in fits]
        best = int(np.argmax(ious))
        if ious[best] < params.min_silhouette_iou:
            return CubeRejection(color, f"fitted cube overlaps its blob only {ious[best]:.2f} "
                                 "(partly hidden?)", pixel_count)
        fit, iou = fits[best], ious[best]
    centroid = points.mean(axis=0)
    x, y, yaw = fit.theta
    if (not np.all(np.isfinite(fit.theta))
            or math.hypot(x - centroid[0], y - centroid[1]) > params.max_refine_shift_m):
        return CubeRejection(color, "model fit diverged", pixel_count)
    if not np.sqrt(np.diag(fit.covariance[:2, :2])).max() <= params.max_position_std_m:
        return CubeRejection(color, "position not pinned down by the visible faces", pixel_count)
    cov = fit.covariance[:2, :2] + params.covariance_floor_m ** 2 * np.eye(2)
    return CubeDetection(color=color,
                         position=np.array([x, y, params.floor_z_m + params.size_m / 2.0]),
                         yaw=wrap_quarter(yaw), raw_centroid=centroid, covariance=cov,
                         yaw_std=float(math.sqrt(max(fit.covariance[2, 2], 0.0))),
                         n_points=int(n), pixel_count=int(pixel_count),
                         residual_sigma_m=float(fit.sigma), silhouette_iou=float(iou))


def touches_side_edge(blob: Blob, width: int, margin_px: int) -> bool:
    """True when the blob's box reaches within ``margin_px`` of the left or right edge."""
    x, _, w, _ = blob.bbox
    return x < margin_px or x + w > width - margin_px


def touches_bottom_edge(blob: Blob, height: int, margin_px: int) -> bool:
    _, y, _, h = blob.bbox
    return y + h > height - margin_px


def merge_color_blobs(blobs: List[Blob], blob_points: List[np.ndarray],
                      params: CubeParams) -> Tuple[np.ndarray, int, List[Blob]]:
    """Points (M, 3), pixel count and the blobs of the largest blob of a colour plus the
    other blobs whose points' centroid lies within ``merge_radius_m`` of it horizontally
    (a cube cut in two by something in front of it)."""
    anchor = None
    pts, count, used = [], 0, []
    for blob, p in zip(blobs, blob_points):
        if p.shape[0] == 0:
            continue
        c = p[:, :2].mean(axis=0)
        if anchor is None:
            anchor = c
        elif np.linalg.norm(c - anchor) > params.merge_radius_m:
            continue
        pts.append(p)
        count += blob.pixel_count
        used.append(blob)
    if not pts:
        return np.zeros((0, 3)), 0, []
    return np.vstack(pts), count, used
