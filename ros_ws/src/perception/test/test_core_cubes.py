"""Cube centre and yaw from synthetic partial views (only the camera-facing faces)."""
import math

import numpy as np
import pytest

from perception.core.cubes import (CubeDetection, CubeParams, CubeRejection, estimate_cube,
                                   merge_color_blobs, touches_side_edge, wrap_quarter)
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
