"""Back-projection, transforms and intrinsics."""
import math

import numpy as np
import pytest

from perception.core.errors import InvalidInputError
from perception.core.geometry import (R_LINK_OPTICAL, CameraIntrinsics, backproject,
                                      camera_link_to_optical, invert_transform, make_transform,
                                      quaternion_to_matrix, transform_points, validate_transform)

INTR = CameraIntrinsics(fx=207.8, fy=207.8, cx=159.5, cy=119.5, width=320, height=240)


def plane_depth(normal, dist, intr=INTR):
    """Depth image (m along z) of the plane n . p = dist seen by a pinhole at the origin."""
    v, u = np.mgrid[0:intr.height, 0:intr.width]
    rays = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones(u.shape)], -1)
    with np.errstate(divide="ignore"):
        z = dist / (rays @ np.asarray(normal, float))
    z[z <= 0] = np.inf
    return z.astype(np.float64)


def test_backprojected_plane_lies_on_the_plane():
    n = np.array([0.0, -0.6, -0.8])  # floor-like plane below and ahead of the camera
    depth = plane_depth(n, -1.2)
    pts, pix = backproject(depth, None, INTR)
    assert pts.shape[0] == np.isfinite(depth).sum() > 10000
    np.testing.assert_allclose(pts @ n, -1.2, atol=1e-9)
    np.testing.assert_allclose(pts[:, 2], depth[pix[:, 0], pix[:, 1]])
    # the same plane, moved into a map frame by a rigid transform
    R = quaternion_to_matrix((0.1, -0.2, 0.3, 0.9))
    T = make_transform(R, (1.0, -2.0, 0.5))
    pm = transform_points(T, pts)
    n_map = R @ n
    d_map = -1.2 + n_map @ T[:3, 3]
    np.testing.assert_allclose(pm @ n_map, d_map, atol=1e-9)
    np.testing.assert_allclose(transform_points(invert_transform(T), pm), pts, atol=1e-9)


def test_known_pixel_goes_to_known_point():
    depth = np.full((240, 320), np.nan)
    depth[119, 159] = 2.0  # about the principal point
    depth[0, 0] = 1.0
    pts, pix = backproject(depth, None, INTR)
    order = np.argsort(pix[:, 0])
    np.testing.assert_allclose(pts[order[0]], [-159.5 / 207.8, -119.5 / 207.8, 1.0])
    np.testing.assert_allclose(pts[order[1]], [-0.5 * 2 / 207.8, -0.5 * 2 / 207.8, 2.0])


def test_invalid_depth_and_mask_are_honoured():
    depth = np.full((240, 320), 1.5)
    depth[:, :100] = np.nan
    depth[:, 100:150] = np.inf
    depth[:, 150:160] = -1.0
    depth[:, 160:170] = 0.1  # nearer than min_depth
    mask = np.zeros((240, 320), bool)
    mask[:, :200] = True
    pts, pix = backproject(depth, mask, INTR, min_depth=0.25, max_depth=6.0)
    assert pts.shape == (240 * 30, 3)
    assert np.all((pix[:, 1] >= 170) & (pix[:, 1] < 200))
    rng = np.random.default_rng(3)
    sub, _ = backproject(depth, mask, INTR, 0.25, 6.0, max_points=100, rng=rng)
    sub2, _ = backproject(depth, mask, INTR, 0.25, 6.0, max_points=100, rng=np.random.default_rng(3))
    assert sub.shape == (100, 3) and np.array_equal(sub, sub2)


def test_intrinsics_from_camera_info_k_and_validation():
    k = [207.8, 0, 159.5, 0, 207.8, 119.5, 0, 0, 1]
    assert CameraIntrinsics.from_k(k, 320, 240) == INTR
    with pytest.raises(InvalidInputError):
        CameraIntrinsics.from_k([0] * 9, 320, 240)
    with pytest.raises(InvalidInputError):
        CameraIntrinsics.from_k([1, 2, 3], 320, 240)


def test_optical_frame_axes_and_transform_validation():
    # camera link pitched down 0.2 rad, like the robot's: optical z = link x
    c, s = math.cos(0.2), math.sin(0.2)
    R_link = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    T = camera_link_to_optical(make_transform(R_link, (0.07, 0.0, 1.0)))
    np.testing.assert_allclose(T[:3, 2], R_link[:, 0])
    np.testing.assert_allclose(T[:3, 0], -R_link[:, 1])
    np.testing.assert_allclose(T[:3, 1], -R_link[:, 2])
    assert np.isclose(np.linalg.det(R_LINK_OPTICAL), 1.0)
    validate_transform(T)
    bad = T.copy()
    bad[:3, :3] *= 2.0
    for wrong in (bad, np.eye(3), np.full((4, 4), np.nan), None):
        with pytest.raises(InvalidInputError):
            validate_transform(wrong)
