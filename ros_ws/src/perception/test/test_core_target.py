"""Target pose from synthetic cylinder point clouds: refinement removes the half-view bias."""
import math

import numpy as np
import pytest

from perception.core.geometry import CameraIntrinsics
from perception.core.plane import Plane
from perception.core.target import (TargetDetection, TargetParams, TargetRejection,
                                    estimate_target, fit_cylinder)

FX = FY = 207.8  # px
INTR = CameraIntrinsics(FX, FY, 159.5, 119.5, 320, 240)
R, H = 0.04, 0.12  # m
TABLE_Z = 0.625  # m


def table_plane():
    return Plane(normal=np.array([0.0, 0.0, 1.0]), offset=-TABLE_Z, inliers=np.ones(500, bool),
                 rms_m=0.005, centroid=np.array([1.0, 0.0, TABLE_Z]))


def visible_cylinder(rng, centre, origin, n_side=250, n_top=60, sigma=0.0):
    """Points on the camera-facing half of the side and on the top cap, with noise
    along the viewing rays (as a depth camera has it)."""
    th = rng.uniform(0, 2 * np.pi, 8 * n_side)
    z = rng.uniform(TABLE_Z, TABLE_Z + H, th.size)
    side = np.column_stack([centre[0] + R * np.cos(th), centre[1] + R * np.sin(th), z])
    normals = np.column_stack([np.cos(th), np.sin(th), np.zeros_like(th)])
    facing = np.einsum("ij,ij->i", normals, origin - side) > 0
    side = side[facing][:n_side]
    rr, a = R * np.sqrt(rng.uniform(0, 1, n_top)), rng.uniform(0, 2 * np.pi, n_top)
    top = np.column_stack([centre[0] + rr * np.cos(a), centre[1] + rr * np.sin(a),
                           np.full(n_top, TABLE_Z + H)])
    pts = np.vstack([side, top])
    d = pts - origin
    rng_m = np.linalg.norm(d, axis=1)
    return origin + d / rng_m[:, None] * (rng_m + rng.normal(0, sigma, rng_m.size))[:, None]


def pixels_of(points, origin):
    """Rough pixel coordinates of points for a camera at origin looking along +x."""
    d = points - origin
    return np.column_stack([119.5 - FY * d[:, 2] / d[:, 0], 159.5 - FX * d[:, 1] / d[:, 0]]).astype(int)


@pytest.mark.parametrize("sigma", [0.0, 0.01])
def test_refined_axis_within_5mm_and_raw_centroid_biased(sigma):
    rng = np.random.default_rng(1)
    origin = np.array([0.0, 0.0, 1.0])
    centre = np.array([1.1, 0.15])
    errs, biases = [], []
    for _ in range(5):
        pts = visible_cylinder(rng, centre, origin, sigma=sigma)
        fit = fit_cylinder(pts, origin, TABLE_Z, TargetParams())
        errs.append(np.linalg.norm(fit.theta - centre))
        view = (centre - origin[:2]) / np.linalg.norm(centre - origin[:2])
        biases.append((pts[:, :2].mean(axis=0) - centre) @ view)
    assert max(errs) < 0.005, errs
    assert min(-b for b in biases) > 0.015, biases  # raw centroid sits towards the camera


def test_estimate_target_reports_centre_covariance_and_confidence():
    rng = np.random.default_rng(2)
    origin = np.array([0.0, 0.0, 1.0])
    centre = np.array([1.0, -0.1])
    pts = visible_cylinder(rng, centre, origin, sigma=0.01)
    det = estimate_target(pts, pixels_of(pts, origin), 300, origin, table_plane(), INTR,
                          TargetParams(), np.random.default_rng(0))
    assert isinstance(det, TargetDetection)
    assert np.linalg.norm(det.position - [*centre, TABLE_Z + H / 2]) < 0.005
    assert np.linalg.norm(det.raw_centroid[:2] - centre) > 0.015
    assert det.covariance.shape == (3, 3) and np.all(np.linalg.eigvalsh(det.covariance) > 0)
    assert 0.5 < det.confidence <= 1.0
    assert abs(det.axis[2]) > 0.7  # a standing cylinder's long axis is vertical
    raw = estimate_target(pts, pixels_of(pts, origin), 300, origin, table_plane(), INTR,
                          TargetParams(), np.random.default_rng(0), refine=False)
    assert np.linalg.norm(raw.position[:2] - centre) > 0.015


def test_gates_reject_false_positives():
    rng = np.random.default_rng(3)
    origin = np.array([0.0, 0.0, 1.0])
    plane, p = table_plane(), TargetParams()
    # a red cylinder floating 0.3 m above the table
    pts = visible_cylinder(rng, (1.0, 0.0), origin) + (0, 0, 0.3)
    rej = estimate_target(pts, pixels_of(pts, origin), 300, origin, plane, INTR, p, rng)
    assert isinstance(rej, TargetRejection) and "table plane" in rej.reason
    # a 0.4 m wide red patch standing on the table: too large
    big = np.column_stack([np.full(400, 1.5), rng.uniform(-0.2, 0.2, 400),
                           rng.uniform(TABLE_Z, TABLE_Z + H, 400)])
    rej = estimate_target(big, pixels_of(big, origin), 400, origin, plane, INTR, p, rng)
    assert isinstance(rej, TargetRejection) and "too large" in rej.reason
    # a speck: too few pixels
    rej = estimate_target(pts[:3], pixels_of(pts[:3], origin), 3, origin, plane, INTR, p, rng)
    assert isinstance(rej, TargetRejection) and "few" in rej.reason


def test_no_plane_falls_back_to_the_points_base():
    rng = np.random.default_rng(4)
    origin = np.array([0.0, 0.0, 1.0])
    pts = visible_cylinder(rng, (0.9, 0.05), origin, sigma=0.005)
    det = estimate_target(pts, pixels_of(pts, origin), 300, origin, None, INTR,
                          TargetParams(), rng)
    assert isinstance(det, TargetDetection)
    assert math.hypot(det.position[0] - 0.9, det.position[1] - 0.05) < 0.01
    assert abs(det.position[2] - (TABLE_Z + H / 2)) < 0.02


def test_silhouette_size_is_right_also_at_the_image_edge():
    """The target's width from its pixels: in the centre and 35 deg off-axis, where a
    pinhole spreads it over about 1.5 x the pixels (the gate once rejected it there)."""
    from perception.core.target import _silhouette_size
    rng_m = 2.4
    for bearing in (0.0, math.radians(35.0)):
        centre = rng_m * np.array([math.sin(bearing), 0.0, math.cos(bearing)])  # optical frame
        th = np.linspace(0, 2 * math.pi, 400)
        ys = np.linspace(-H / 2, H / 2, 20)
        pts = np.array([[centre[0] + R * math.cos(t), centre[1] + y, centre[2] + R * math.sin(t)]
                        for t in th for y in ys])
        cols = np.round(INTR.fx * pts[:, 0] / pts[:, 2] + INTR.cx).astype(int)
        rows = np.round(INTR.fy * pts[:, 1] / pts[:, 2] + INTR.cy).astype(int)
        w, h = _silhouette_size(np.column_stack([rows, cols]), rng_m, INTR)
        assert 2 * R < w < 2 * R + 2.5 * rng_m / FX, (bearing, w)  # within a pixel or so
        assert H < h < H + 2.5 * rng_m / FY, (bearing, h)
