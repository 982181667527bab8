"""Pose maths against hand-computed values."""
import math

import numpy as np
import pytest

from navgrasp_common.core.pose import (DegenerateQuaternion, Pose2D, planar_pose_matrix,
                                       quaternion_of_yaw, wrap_angle, yaw_of_quaternion)


@pytest.mark.parametrize("yaw", [0.0, 0.3, -2.0, math.pi - 1e-9, 3.0])
def test_yaw_round_trip(yaw):
    assert yaw_of_quaternion(*quaternion_of_yaw(yaw)) == pytest.approx(yaw, abs=1e-12)


def test_scaled_quaternion_gives_the_yaw_of_its_unit_version():
    x, y, z, w = quaternion_of_yaw(0.3)
    assert yaw_of_quaternion(2 * x, 2 * y, 2 * z, 2 * w) == pytest.approx(0.3, abs=1e-12)
    assert yaw_of_quaternion(0.01 * x, 0.01 * y, 0.01 * z, 0.01 * w) == pytest.approx(0.3, abs=1e-12)


@pytest.mark.parametrize("q", [(0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1e-9, 0.0),
                               (float("nan"), 0.0, 0.0, 1.0), (0.0, 0.0, float("inf"), 1.0)])
def test_degenerate_quaternions_are_refused(q):
    with pytest.raises(DegenerateQuaternion):
        yaw_of_quaternion(*q)


def test_wrap_angle():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-7.0) == pytest.approx(-7.0 + 2 * math.pi)


def test_pose_compose_inverse_and_points():
    a = Pose2D(1.0, 2.0, math.pi / 2)
    assert a.apply(1.0, 0.0) == pytest.approx((1.0, 3.0))
    assert a.to_local(1.0, 3.0) == pytest.approx((1.0, 0.0))
    b = Pose2D(0.5, -0.2, 0.4)
    ab = a.compose(b)
    assert (ab.x, ab.y, ab.yaw) == pytest.approx((1.2, 2.5, math.pi / 2 + 0.4))
    ident = a.compose(a.inverse())
    assert (ident.x, ident.y, ident.yaw) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    pts = np.array([[1.0, 0.0], [0.0, 1.0]])
    assert a.apply_points(pts) == pytest.approx(np.array([[1.0, 3.0], [0.0, 2.0]]))
    T = planar_pose_matrix(1.0, 2.0, math.pi / 2)
    assert (T @ np.array([1.0, 0.0, 0.5, 1.0]))[:3] == pytest.approx([1.0, 3.0, 0.5])
    assert a.heading_error_to(Pose2D(0, 0, -math.pi + 0.1)) == pytest.approx(-3 * math.pi / 2 + 0.1 + 2 * math.pi)
