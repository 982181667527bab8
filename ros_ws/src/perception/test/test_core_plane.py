"""RANSAC plane fit."""
import numpy as np

from perception.core.plane import PlaneParams, fit_plane_ransac


def noisy_plane_with_outliers(rng, n_in=700, outlier_frac=0.3, noise=0.005):
    normal = np.array([0.02, -0.03, 1.0])
    normal /= np.linalg.norm(normal)
    height = 0.625
    xy = rng.uniform(-0.7, 0.7, (n_in, 2)) + (2.0, 1.0)
    z = (height * normal[2] - normal[0] * (xy[:, 0] - 2.0) - normal[1] * (xy[:, 1] - 1.0)) / normal[2]
    inl = np.column_stack([xy, z]) + rng.normal(0, noise, (n_in, 3)) * normal
    n_out = int(round(n_in * outlier_frac / (1 - outlier_frac)))
    out = rng.uniform((1.3, 0.3, 0.0), (2.7, 1.7, 1.2), (n_out, 3))
    pts = np.vstack([inl, out])
    is_in = np.r_[np.ones(n_in, bool), np.zeros(n_out, bool)]
    perm = rng.permutation(len(pts))
    return pts[perm], is_in[perm], normal, -normal @ np.array([2.0, 1.0, height])


def test_recovers_known_plane_with_30_percent_outliers():
    rng = np.random.default_rng(11)
    pts, is_in, normal, offset = noisy_plane_with_outliers(rng)
    plane = fit_plane_ransac(pts, PlaneParams(), np.random.default_rng(0))
    assert plane is not None
    angle = np.degrees(np.arccos(np.clip(plane.normal @ normal, -1, 1)))
    assert angle < 0.5
    assert abs(plane.offset - offset) < 0.005
    assert abs(plane.height - 0.625) < 0.005
    # inlier mask: nearly all true inliers, and outliers only where they happen to be near
    assert plane.inliers[is_in].mean() > 0.97
    near = np.abs(pts @ normal + offset) < 0.02
    assert not np.any(plane.inliers & ~is_in & ~near)
    assert plane.rms_m < 0.01 and plane.tilt_deg() < 3.0


def test_seeded_generator_makes_it_deterministic():
    pts, *_ = noisy_plane_with_outliers(np.random.default_rng(5))
    a = fit_plane_ransac(pts, PlaneParams(), np.random.default_rng(7))
    b = fit_plane_ransac(pts, PlaneParams(), np.random.default_rng(7))
    assert np.array_equal(a.normal, b.normal) and a.offset == b.offset


def test_tilt_gate_and_too_few_points():
    rng = np.random.default_rng(2)
    wall = np.column_stack([np.full(300, 3.0), rng.uniform(-1, 1, 300), rng.uniform(0, 1, 300)])
    assert fit_plane_ransac(wall, PlaneParams(), np.random.default_rng(0)) is None
    vertical = fit_plane_ransac(wall, PlaneParams(max_tilt_deg=180.0), np.random.default_rng(0))
    assert vertical is not None and abs(abs(vertical.normal[0]) - 1.0) < 1e-6
    assert fit_plane_ransac(wall[:10], PlaneParams(), np.random.default_rng(0)) is None


def test_min_inlier_ratio():
    rng = np.random.default_rng(4)
    pts, *_ = noisy_plane_with_outliers(rng, n_in=100, outlier_frac=0.9)
    assert fit_plane_ransac(pts, PlaneParams(min_inlier_ratio=0.5), np.random.default_rng(0)) is None
