"""Clearance computation: box distance lower bounds, the cylinder's octagon, pair lists."""
import math

import numpy as np
import pytest

from arm_control.core.collision import (OBJECT, TABLE, box_distance_lower_bound, cylinder_pieces,
                                        make_obstacles, table_pieces)
from arm_control.core.kinematics import axis_angle_matrices, transform
from navgrasp_common.core.pose import Pose2D

from arm_fixtures import make_table

RNG_SEED = 11


def _dist(cA, RA, hA, cB, RB, hB, iterations=32):
    return float(box_distance_lower_bound(np.array([cA], float), np.array([RA], float), np.array([hA], float),
                                          np.array([cB], float), np.array([RB], float), np.array([hB], float),
                                          iterations)[0])


def test_box_distances_of_simple_layouts():
    I = np.eye(3)
    h = (0.1, 0.1, 0.1)
    assert _dist((0, 0, 0), I, h, (0.5, 0, 0), I, h) == pytest.approx(0.3)  # face to face
    assert _dist((0, 0, 0), I, h, (0.5, 0.5, 0), I, h) == pytest.approx(0.3 * math.sqrt(2))  # edge to edge
    assert _dist((0, 0, 0), I, h, (0.5, 0.5, 0.5), I, h) == pytest.approx(0.3 * math.sqrt(3))  # corner
    assert _dist((0, 0, 0), I, h, (0.15, 0, 0), I, h) == 0.0  # overlapping
    R45 = axis_angle_matrices(np.array([0.0, 0.0, 1.0]), np.array(math.pi / 4))
    # a cube turned 45 degrees presents its edge: half diagonal 0.1 sqrt(2)
    assert _dist((0, 0, 0), I, h, (0.5, 0, 0), R45, h) == pytest.approx(0.4 - 0.1 * math.sqrt(2), abs=1e-9)


def _surface_points(c, R, h, n=7):
    g = np.linspace(-1, 1, n)
    pts = []
    for axis in range(3):
        for sign in (-1, 1):
            a, b = [k for k in range(3) if k != axis]
            for u in g:
                for v in g:
                    p = np.zeros(3)
                    p[axis], p[a], p[b] = sign, u, v
                    pts.append(p * h)
    return np.array(pts) @ R.T + c


def test_box_distance_is_a_lower_bound_and_nearly_tight():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(60):
        hA, hB = rng.uniform(0.01, 0.15, 3), rng.uniform(0.01, 0.15, 3)
        RA = axis_angle_matrices(_unit(rng), np.array(rng.uniform(0, math.pi)))
        RB = axis_angle_matrices(_unit(rng), np.array(rng.uniform(0, math.pi)))
        cB = _unit(rng) * rng.uniform(0.2, 0.5)
        d = _dist(np.zeros(3), RA, hA, cB, RB, hB, 16)
        # sampled surfaces: an upper bound of the true distance
        pa, pb = _surface_points(np.zeros(3), RA, hA), _surface_points(cB, RB, hB)
        sampled = np.min(np.linalg.norm(pa[:, None] - pb[None], axis=2))
        assert d <= sampled + 1e-9
        if sampled > 0.02:
            assert d >= sampled - 0.02  # grid spacing and convergence slack


def _unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def test_cylinder_octagon_contains_the_cylinder():
    frame = transform(None, (0.3, -0.2, 0.7))
    pieces = cylinder_pieces(frame, 0.04, 0.12, 0, "target")
    assert len(pieces) == 2
    ang = np.linspace(0, 2 * math.pi, 64)
    rim = np.stack([0.3 + 0.04 * np.cos(ang), -0.2 + 0.04 * np.sin(ang), np.full_like(ang, 0.76)], 1)
    for p in pieces:
        local = (rim - p.frame[:3, 3]) @ p.frame[:3, :3]
        assert np.all(np.abs(local) <= p.half + 1e-12)


def test_table_pieces_in_the_base_frame():
    table = make_table(Pose2D(1.0, 0.0, 0.0))
    pieces = table_pieces(table, Pose2D(0.0, 0.0, 0.0))
    top = pieces[0]
    np.testing.assert_allclose(top.frame[:3, 3], (1.0, 0.0, 0.6))
    np.testing.assert_allclose(top.half, (0.75, 0.4, 0.025))
    assert len(pieces) == 5
    # seen from a base at (1, -1) facing +y, the table centre is 1 m straight ahead
    moved = table_pieces(table, Pose2D(1.0, -1.0, math.pi / 2))
    np.testing.assert_allclose(moved[0].frame[:3, 3], (1.0, 0.0, 0.6), atol=1e-12)
    np.testing.assert_allclose(moved[0].frame[:3, 0], (0.0, -1.0, 0.0), atol=1e-12)


def test_self_pairs_skip_parents_and_include_the_camera(arm):
    checker = arm.solver.checker
    pairs = set(checker.self_link_pairs)
    assert ("forearm_link", "upper_arm_link") not in pairs  # parent and child
    assert ("lift_link", "torso_link") not in pairs
    assert ("gripper_base_link", "left_finger_link") not in pairs
    assert ("forearm_link", "rgbd_camera_link") in pairs  # visual-only housing, included
    assert ("left_finger_link", "right_finger_link") in pairs
    assert ("base_link", "wrist_link") in pairs
    assert not any(a in ("base_link", "torso_link") and b in ("base_link", "torso_link") for a, b in pairs)


def test_clearances_by_category(arm):
    table = make_table(Pose2D(1.2, 0.0, math.pi / 2))  # depth along x: near edge at x = 0.8, legs at y = +-0.7
    obs = make_obstacles(table, Pose2D(0.0, 0.0, 0.0), target=(np.array([0.3, 0.6, 0.2]), 0.04, 0.12))
    Q = np.zeros((3, 6))
    Q[0, 0] = 0.2  # arm straight forward at 0.60 m: through the top slab (0.575 - 0.625)
    Q[1, 0] = 0.1  # at 0.50 m, under the top: the wrist's top corner (0.78, 0.525) to the edge (0.8, 0.575)
    Q[2, 0] = 0.0  # at 0.40 m: everything farther than the cap
    c = arm.solver.checker.clearances(Q, obs)
    assert c.of(TABLE)[0] == 0.0
    assert c.of(TABLE)[1] == pytest.approx(math.hypot(0.02, 0.05), abs=1e-6)
    assert c.closest[TABLE][1] == ("wrist_link", "table_top")
    assert c.of(TABLE)[2] == pytest.approx(arm.solver.checker.config.cap)
    assert np.all(c.of(OBJECT) > 0.1)
