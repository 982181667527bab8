"""Cube centre and yaw from synthetic partial views (only the camera-facing faces)."""
import math

import numpy as np
import pytest

from perception.core.cubes import (CubeDetection, CubeParams, CubeRejection, estimate_cube,
                                   merge_color_blobs, silhouette_iou, touches_side_edge, wrap_quarter)
from perception.core.geometry import CameraIntrinsics
from perception.core.segmentation import Blob

S = 0.4  # m


def visible_cube(rng, centre_xy, yaw, origin, n=400, sigma=0.0):
    """Points on the faces of a floor-standing cube that face the camera, noisy along rays."""
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    centre = np.array([centre_xy[0], centre_xy[1], S / 2])
    pts = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            normal = np.zeros(3)
            normal[axis] = sign
            face_c = centre + R @ (normal * S / 2)
            if (R @ normal) @ (origin - face_c) <= 0:
                continue
            local = rng.uniform(-S / 2, S / 2, (n, 3))
            local[:, axis] = sign * S / 2
            pts.append(centre + local @ R.T)
    pts = np.vstack(pts)
    pts = pts[rng.choice(len(pts), n, replace=False)]
    d = pts - origin
    r = np.linalg.norm(d, axis=1)
    return origin + d / r[:, None] * (r + rng.normal(0, sigma, n))[:, None]


@pytest.mark.parametrize("yaw,sigma", [(0.0, 0.0), (0.3, 0.02), (-0.6, 0.02)])
def test_partial_cube_centre_and_yaw(yaw, sigma):
    rng = np.random.default_rng(8)
    origin = np.array([0.0, 0.0, 1.0])
    centre = (1.8, -0.6)
    pts = visible_cube(rng, centre, yaw, origin, sigma=sigma)
    det = estimate_cube("blue", pts, pts.shape[0], origin, CubeParams(), np.random.default_rng(0))
    assert isinstance(det, CubeDetection)
    assert math.hypot(det.position[0] - centre[0], det.position[1] - centre[1]) < 0.015
    assert abs(det.position[2] - S / 2) < 1e-9
    assert abs(wrap_quarter(det.yaw - yaw)) < math.radians(3.0)
    # without the known size the visible faces' centroid is well off the centre
    assert math.hypot(det.raw_centroid[0] - centre[0], det.raw_centroid[1] - centre[1]) > 0.05
    assert det.covariance.shape == (2, 2) and det.color == "blue"


def test_cube_gates():
    rng = np.random.default_rng(9)
    origin = np.array([0.0, 0.0, 1.0])
    flat = np.column_stack([rng.uniform(1, 1.5, 200), rng.uniform(-0.2, 0.2, 200), np.full(200, 0.4)])
    rej = estimate_cube("orange", flat, 200, origin, CubeParams(), rng)
    assert isinstance(rej, CubeRejection) and "flat" in rej.reason
    high = visible_cube(rng, (1.5, 0.0), 0.0, origin) + (0, 0, 0.6)
    rej = estimate_cube("orange", high, 400, origin, CubeParams(), rng)
    assert isinstance(rej, CubeRejection) and "high" in rej.reason
    rej = estimate_cube("orange", high[:5], 5, origin, CubeParams(), rng)
    assert isinstance(rej, CubeRejection) and "few" in rej.reason


def test_wrap_quarter_and_merging():
    assert math.isclose(wrap_quarter(math.pi / 2 + 0.1), 0.1)
    assert math.isclose(wrap_quarter(-math.pi / 4 - 0.1), math.pi / 4 - 0.1)
    dummy = [Blob("blue", np.zeros((2, 2), bool), np.zeros((0, 1, 2), np.int32), n, (0, 0, 1, 1), (0, 0))
             for n in (100, 50, 20)]
    pts = [np.full((100, 3), (1.0, 1.0, 0.2)), np.full((50, 3), (1.3, 1.0, 0.2)),
           np.full((20, 3), (3.0, 1.0, 0.2))]
    merged, count, used = merge_color_blobs(dummy, pts, CubeParams())
    assert merged.shape == (150, 3) and count == 150 and used == dummy[:2]


def test_edge_and_range_gates():
    blob = Blob("blue", np.zeros((2, 2), bool), np.zeros((0, 1, 2), np.int32), 100, (0, 50, 30, 40), (0, 0))
    assert touches_side_edge(blob, 320, 1)
    blob.bbox = (290, 50, 30, 40)
    assert touches_side_edge(blob, 320, 1)
    blob.bbox = (100, 200, 30, 40)  # at the bottom edge: the known size still fixes the cube
    assert not touches_side_edge(blob, 320, 1)
    rng = np.random.default_rng(0)
    yy, zz = np.meshgrid(np.linspace(-0.2, 0.2, 20), np.linspace(0.0, 0.4, 20))
    face = np.column_stack([np.full(400, 4.0), yy.ravel(), zz.ravel()])  # the face towards x = 0
    origin = np.array([0.0, 0.0, 1.0])
    rej = estimate_cube("blue", face, 400, origin, CubeParams(), rng)
    assert isinstance(rej, CubeRejection) and rej.reason == "farther than max_range_m"
    rej = estimate_cube("blue", face - (2.0, 0, 0), 400, origin, CubeParams(), rng, cut_by_edge=True)
    assert isinstance(rej, CubeRejection) and "edge" in rej.reason
    det = estimate_cube("blue", face - (2.0, 0, 0), 400, origin, CubeParams(), rng)
    assert isinstance(det, CubeDetection) and np.allclose(det.position[:2], (2.2, 0.0), atol=0.01)
    top = face[face[:, 2] >= 0.3] - (2.0, 0, 0)  # the upper quarter, as over a table edge
    rej = estimate_cube("blue", top, 100, origin, CubeParams(), rng)
    assert isinstance(rej, CubeRejection) and rej.reason == "only its top is in sight"
    det = estimate_cube("blue", top, 100, origin, CubeParams(), rng, cut_at_bottom=True)
    assert not (isinstance(det, CubeRejection) and det.reason == "only its top is in sight")
    line = np.column_stack([np.full(400, 2.0), np.linspace(-0.2, 0.2, 400), np.linspace(0.0, 0.4, 400)])
    rej = estimate_cube("blue", line, 400, origin, CubeParams(), rng)  # a diagonal line pins nothing
    assert isinstance(rej, CubeRejection) and "not pinned down" in rej.reason


INTR = CameraIntrinsics(207.8, 207.8, 160.0, 119.0, 320, 240)


def camera_looking_along_x(height: float = 1.0) -> np.ndarray:
    """T_map_optical of a level camera at (0, 0, height) looking along map x."""
    T = np.eye(4)
    T[:3, :3] = np.column_stack([[0, -1, 0], [0, 0, -1], [1, 0, 0]])  # optical x, y, z in map
    T[:3, 3] = (0.0, 0.0, height)
    return T


def ray_cast_mask(T: np.ndarray, centre_xy, yaw: float) -> np.ndarray:
    """Pixels whose ray hits the floor-standing cube (slab test, written here on purpose)."""
    cols, rows = np.meshgrid(np.arange(INTR.width), np.arange(INTR.height))
    d_opt = np.stack([(cols - INTR.cx) / INTR.fx, (rows - INTR.cy) / INTR.fy, np.ones(cols.shape)], -1)
    d = d_opt.reshape(-1, 3) @ T[:3, :3].T
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    o = R.T @ (T[:3, 3] - np.array([centre_xy[0], centre_xy[1], S / 2]))
    u = d @ R  # ray directions in the cube's frame
    with np.errstate(divide="ignore", invalid="ignore"):
        ta, tb = (-S / 2 - o) / u, (S / 2 - o) / u
    t_near = np.nanmax(np.minimum(ta, tb), axis=1)
    t_far = np.nanmin(np.maximum(ta, tb), axis=1)
    return ((t_near <= t_far) & (t_far > 0)).reshape(cols.shape)


@pytest.mark.parametrize("yaw", [0.0, 0.5])
def test_silhouette_iou_prefers_the_true_pose(yaw):
    T = camera_looking_along_x()
    centre = (2.5, 0.3)
    mask = ray_cast_mask(T, centre, yaw)
    assert mask.sum() > 500
    params = CubeParams()
    true = silhouette_iou(np.array([*centre, yaw]), mask, T, INTR, params)
    assert true > 0.95
    # the mirrored yaw (the wrong start of a noisy fit) and a 5 cm slide both overlap less
    assert silhouette_iou(np.array([*centre, -yaw - 0.35]), mask, T, INTR, params) < true - 0.05
    assert silhouette_iou(np.array([centre[0], centre[1] + 0.05, yaw]), mask, T, INTR, params) < true - 0.05
    # a cube behind the camera is not drawn
    assert silhouette_iou(np.array([-2.5, 0.0, yaw]), mask, T, INTR, params) == 0.0


def test_silhouette_picks_the_yaw_start_and_gates():
    rng = np.random.default_rng(3)
    origin = np.array([0.0, 0.0, 1.0])
    yaw, centre = 0.6, (2.0, 0.2)
    pts = visible_cube(rng, centre, yaw, origin, sigma=0.02)
    params = CubeParams()

    def favour(target_yaw):
        return lambda th: 1.0 - abs(wrap_quarter(th[2] - target_yaw))
    det = estimate_cube("pink", pts, pts.shape[0], origin, params, np.random.default_rng(0),
                        silhouette=favour(wrap_quarter(yaw)))
    assert isinstance(det, CubeDetection)
    assert abs(wrap_quarter(det.yaw - yaw)) < math.radians(5.0) and det.silhouette_iou > 0.9
    rej = estimate_cube("pink", pts, pts.shape[0], origin, params, np.random.default_rng(0),
                        silhouette=lambda th: 0.5)
    assert isinstance(rej, CubeRejection) and "overlaps its blob only 0.50" in rej.reason
