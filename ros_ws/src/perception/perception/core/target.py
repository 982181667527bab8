"""Pose of the red cylinder from its points: gates, PCA, and a known-size model fit.

A camera sees only the front half of the cylinder, so the centroid of its surface
points lies about pi*r/4 (pixel-uniform sampling of the side) in front of the axis.
:func:`fit_cylinder` removes that bias by fitting a standing cylinder of the *known*
radius and height to the measured ranges along each pixel's viewing ray: for a
hypothesised axis position (x, y) every ray is intersected with the model (side or top
cap) and the residual is measured range minus predicted range (m), Huber-weighted. The
base of the cylinder is the table plane.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np

from .fitting import FitParams, robust_fit
from .geometry import CameraIntrinsics
from .plane import Plane


@dataclass(frozen=True)
class TargetParams:
    radius_m: float = 0.04  # known cylinder radius (m)
    height_m: float = 0.12  # known cylinder height (m)
    min_pixels: int = 6  # blob pixels needed (px)
    min_points: int = 6  # points with valid depth needed
    max_points: int = 400  # points used by the fit (random subset beyond)
    height_margin_m: float = 0.04  # points kept from -margin to height+margin above the plane (m)
    min_on_table_ratio: float = 0.6  # fraction of points that must lie in that slab
    max_width_m: float = 0.14  # silhouette width gate (m), 2r plus margin
    max_tall_m: float = 0.20  # silhouette height gate (m), h plus margin
    min_size_m: float = 0.01  # silhouette must be at least this wide and tall (m)
    max_refine_shift_m: float = 0.08  # refined axis at most this far from the raw centroid (m)
    covariance_floor_m: float = 0.003  # std dev added in quadrature to each axis (m)
    no_plane_base_z_m: Tuple[float, float] = (0.4, 1.2)  # base height range without a plane (m)
    no_plane_base_std_m: float = 0.03  # std dev of that base height estimate (m)
    fit: FitParams = field(default_factory=FitParams)


@dataclass
class TargetDetection:
    """The cylinder in map coordinates.

    ``position``: (3,) m, the axis point at mid-height (the cylinder's centre);
    ``raw_centroid``: (3,) m, mean of the visible points (biased towards the camera);
    ``axis``: (3,) unit first principal axis of the points (PCA); ``dimensions``: (3,)
    m, 5-95 % extents of the points along the principal axes; ``covariance``: (3, 3) m^2
    of ``position``; ``confidence``: 0..1 (inlier fraction times the visible fraction of
    the expected silhouette); ``n_points``: points used; ``pixel_count``: blob pixels;
    ``residual_sigma_m``: robust std dev of the range residuals (m).
    """
    position: np.ndarray
    raw_centroid: np.ndarray
    axis: np.ndarray
    dimensions: np.ndarray
    covariance: np.ndarray
    confidence: float
    n_points: int
    pixel_count: int
    residual_sigma_m: float
    blob_index: int = -1


@dataclass
class TargetRejection:
    """Why a red blob was not taken as the target (``reason``) and its pixel count."""
    reason: str
    pixel_count: int
    blob_index: int = -1


def pca(points: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centroid (3,), axes (3, 3) rows = principal directions, largest first,
    extents (3,) m between the 5th and 95th percentile along each axis)."""
    c = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - c, full_matrices=False)
    proj = (points - c) @ vt.T
    lo, hi = np.percentile(proj, EXTENT_PERCENTILES, axis=0)
    return c, vt, hi - lo


GRAZING_MIN_COS = 0.2  # |cos| between ray and surface normal below which the Jacobian is capped
EXTENT_PERCENTILES = (5.0, 95.0)  # point spread measured between these percentiles (%)
BASE_PERCENTILE = 5.0  # without a table plane, the base is this percentile of the points' z (%)
MIN_NORM = 1e-9  # guard for normalising a zero-length horizontal view direction (m)


def cylinder_range_residuals(centre: np.ndarray, origin: np.ndarray, rays: np.ndarray,
                             ranges: np.ndarray, points: np.ndarray, z_base: float,
                             radius: float, height: float) -> Tuple[np.ndarray, np.ndarray]:
    """Residuals (N,) m and Jacobian (N, 2) of a standing cylinder with axis at ``centre`` (x, y).

    ``origin`` (3,) camera position, ``rays`` (N, 3) unit viewing directions, ``ranges``
    (N,) measured distances along them, ``points`` = origin + ranges * rays. For a ray
    that hits the model (side or top cap): measured minus predicted range; for one that
    misses: the signed distance of the measured point to the model (positive outside).
    """
    c = np.asarray(centre, dtype=float)
    z_top = z_base + height
    uxy = rays[:, :2]
    o2 = origin[:2] - c  # (2,)
    a = np.einsum("ij,ij->i", uxy, uxy)
    b = 2.0 * (uxy @ o2)
    cc = o2 @ o2 - radius ** 2
    disc = b * b - 4.0 * a * cc
    hit_side = disc >= 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        t_side = (-b - np.sqrt(np.where(hit_side, disc, 0.0))) / (2.0 * a)
    z_side = origin[2] + t_side * rays[:, 2]
    hit_side &= (z_side >= z_base) & (z_side <= z_top) & (t_side > 0.0)
    t_pred = np.where(hit_side, t_side, np.inf)
    hit_cap = np.zeros_like(hit_side)
    if origin[2] > z_top:
        with np.errstate(divide="ignore", invalid="ignore"):
            t_cap = (z_top - origin[2]) / rays[:, 2]
        cap_xy = origin[:2] + t_cap[:, None] * uxy - c
        hit_cap = (np.einsum("ij,ij->i", cap_xy, cap_xy) <= radius ** 2) & (t_cap > 0.0)
        cap_first = hit_cap & (t_cap < t_pred)
        t_pred = np.where(cap_first, t_cap, t_pred)
        hit_side &= ~cap_first
        hit_cap = cap_first
    hit = hit_side | hit_cap
    # misses: signed distance of the measured point to the solid
    rel = points[:, :2] - c
    dist = np.sqrt(np.einsum("ij,ij->i", rel, rel))
    d_rad = dist - radius
    d_z = np.maximum(z_base - points[:, 2], points[:, 2] - z_top)
    out_r, out_z = np.maximum(d_rad, 0.0), np.maximum(d_z, 0.0)
    outside = np.sqrt(out_r ** 2 + out_z ** 2)
    sdf = outside + np.minimum(np.maximum(d_rad, d_z), 0.0)
    radial_dir = rel / np.maximum(dist, MIN_NORM)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        g_out = np.where(outside > 0.0, out_r / np.where(outside > 0.0, outside, 1.0),
                         (d_rad >= d_z).astype(float))
    J = -g_out[:, None] * radial_dir
    r = np.where(hit, ranges - np.where(hit, t_pred, 0.0), sdf)
    # side hits: q = hit point relative to the axis; dt/dc = q / (q . u)
    q = o2 + np.where(hit_side, t_side, 0.0)[:, None] * uxy
    qu = np.einsum("ij,ij->i", q, uxy)
    cap = -GRAZING_MIN_COS * radius * np.sqrt(a)
    qu = np.minimum(qu, cap)  # entering hits have q . u < 0; keep away from grazing
    J = np.where(hit_side[:, None], -q / qu[:, None], J)
    J = np.where(hit_cap[:, None], 0.0, J)
    return r, J


def fit_cylinder(points: np.ndarray, origin: np.ndarray, z_base: float, params: TargetParams):
    """Axis (x, y) of the known cylinder standing at ``z_base`` that best explains the
    points seen from ``origin`` (all map frame, m). Returns :class:`FitResult`; its
    ``theta`` is (x, y) m and ``covariance`` (2, 2) m^2.

    Initial guess: the centroid pushed back by pi*r/4 along the horizontal viewing
    direction (the mean depth offset of a pixel-sampled half cylinder).
    """
    pts = np.asarray(points, dtype=float)
    origin = np.asarray(origin, dtype=float)
    d = pts - origin
    ranges = np.linalg.norm(d, axis=1)
    rays = d / ranges[:, None]
    centroid = pts.mean(axis=0)
    view = centroid[:2] - origin[:2]
    view /= max(np.linalg.norm(view), MIN_NORM)
    theta0 = centroid[:2] + (np.pi / 4.0) * params.radius_m * view

    def model(theta):
        return cylinder_range_residuals(theta, origin, rays, ranges, pts, z_base,
                                        params.radius_m, params.height_m)

    return robust_fit(model, theta0, params.fit)


def _ray(intr: CameraIntrinsics, row: float, col: float) -> np.ndarray:
    d = np.array([(col - intr.cx) / intr.fx, (row - intr.cy) / intr.fy, 1.0])
    return d / np.linalg.norm(d)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return math.acos(float(np.clip(a @ b, -1.0, 1.0)))


def _silhouette_size(pixels: np.ndarray, range_m: float, intr: CameraIntrinsics):
    """(width, height) m of the pixel set at ``range_m``: the angles its outer pixel
    edges subtend (through its middle row and column) times the range. Angles, not
    pixel counts over the focal length: towards the image's edges a pinhole spreads an
    object over more pixels (1 / cos of the off-axis angle and more)."""
    rows, cols = pixels[:, 0], pixels[:, 1]
    r_mid, c_mid = 0.5 * (rows.min() + rows.max()), 0.5 * (cols.min() + cols.max())
    w = _angle(_ray(intr, r_mid, cols.min() - 0.5), _ray(intr, r_mid, cols.max() + 0.5)) * range_m
    h = _angle(_ray(intr, rows.min() - 0.5, c_mid), _ray(intr, rows.max() + 0.5, c_mid)) * range_m
    return float(w), float(h)


def estimate_target(points: np.ndarray, pixels: np.ndarray, pixel_count: int,
                    origin: np.ndarray, plane: Optional[Plane], intr: CameraIntrinsics,
                    params: TargetParams, rng: np.random.Generator, refine: bool = True):
    """Target from one red blob's map-frame points (N, 3) and their pixels (N, 2 row/col).

    ``origin`` is the camera position in map (m); ``plane`` the table (None: the base is
    the 5th percentile of the points' z, which must then lie in ``no_plane_base_z_m``). Returns a :class:`TargetDetection`, or a
    :class:`TargetRejection` naming the failed gate. ``refine=False`` reports the raw
    centroid as the position (for comparison only).
    """
    n = points.shape[0]
    if pixel_count < params.min_pixels:
        return TargetRejection("too few pixels", pixel_count)
    if n < params.min_points:
        return TargetRejection("too few depth points", pixel_count)
    if plane is not None:
        h = plane.signed_distance(points)
        slab = (h >= -params.height_margin_m) & (h <= params.height_m + params.height_margin_m)
        if np.count_nonzero(slab) < params.min_on_table_ratio * n:
            return TargetRejection("not standing on the table plane", pixel_count)
        points, pixels = points[slab], pixels[slab]
        n = points.shape[0]
        if n < params.min_points:
            return TargetRejection("too few depth points on the table", pixel_count)
    centroid = points.mean(axis=0)
    rng_m = float(np.median(np.linalg.norm(points - origin, axis=1)))
    width, tall = _silhouette_size(pixels, rng_m, intr)
    if width > params.max_width_m or tall > params.max_tall_m:
        return TargetRejection(f"too large ({width:.3f} x {tall:.3f} m)", pixel_count)
    if width < params.min_size_m or tall < params.min_size_m:
        return TargetRejection(f"too small ({width:.3f} x {tall:.3f} m)", pixel_count)
    _, axes, dims = pca(points)
    axis = axes[0] if axes[0][2] >= 0 else -axes[0]
    if plane is not None:
        z_base = plane.height_at(centroid[0], centroid[1])
    else:
        z_base = float(np.percentile(points[:, 2], BASE_PERCENTILE))
        lo, hi = params.no_plane_base_z_m
        if not lo <= z_base <= hi:
            return TargetRejection(f"base height {z_base:.2f} m not table-like (no plane)", pixel_count)
    if n > params.max_points:
        keep = rng.choice(n, size=params.max_points, replace=False)
        fit_pts = points[keep]
    else:
        fit_pts = points
    floor2 = params.covariance_floor_m ** 2
    z_var = (plane.rms_m ** 2 / max(np.count_nonzero(plane.inliers), 1) if plane is not None
             else params.no_plane_base_std_m ** 2) + floor2
    if refine:
        fit = fit_cylinder(fit_pts, origin, z_base, params)
        xy = fit.theta
        if plane is not None:
            z_base = plane.height_at(xy[0], xy[1])
        if not np.all(np.isfinite(xy)) or np.linalg.norm(xy - centroid[:2]) > params.max_refine_shift_m:
            return TargetRejection("model fit diverged", pixel_count)
        cov = np.zeros((3, 3))
        cov[:2, :2] = fit.covariance + floor2 * np.eye(2)
        cov[2, 2] = z_var
        inlier_frac = float(np.mean(fit.inliers))
        sigma = fit.sigma
        position = np.array([xy[0], xy[1], z_base + params.height_m / 2.0])
    else:
        position = centroid.copy()
        sigma = float(np.std(np.linalg.norm(points - origin, axis=1)))
        cov = np.diag([sigma ** 2 / n + floor2] * 2 + [z_var])
        inlier_frac = 1.0
    expected_px = intr.fx * intr.fy * (2.0 * params.radius_m * params.height_m) / rng_m ** 2
    confidence = inlier_frac * min(1.0, pixel_count / expected_px)
    return TargetDetection(position=position, raw_centroid=centroid, axis=axis, dimensions=dims,
                           covariance=cov, confidence=float(confidence), n_points=int(n),
                           pixel_count=int(pixel_count), residual_sigma_m=float(sigma))


def best_target(candidates: List) -> Optional[TargetDetection]:
    """The detection with the highest confidence among candidates (rejections ignored)."""
    dets = [c for c in candidates if isinstance(c, TargetDetection)]
    return max(dets, key=lambda d: d.confidence) if dets else None
