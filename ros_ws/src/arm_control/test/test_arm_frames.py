"""map <-> base_link for a planar base pose; quaternions."""
import math

import numpy as np
import pytest

from arm_control.core.collision import map_to_base_matrix
from arm_control.core.frames import (base_to_map_matrix, base_to_map_point, base_to_map_vector,
                                     map_to_base_point, map_to_base_vector, matrix_of_quaternion,
                                     quaternion_of_matrix)
from arm_control.core.kinematics import rpy_matrix
from navgrasp_common.core.pose import Pose2D


def test_points_and_vectors_round_trip():
    base = Pose2D(1.0, -2.0, math.pi / 2)
    # a point 1 m ahead of a base facing +y is 1 m further along +y in map
    np.testing.assert_allclose(base_to_map_point(base, (1.0, 0.0, 0.7)), (1.0, -1.0, 0.7), atol=1e-12)
    np.testing.assert_allclose(map_to_base_point(base, (1.0, -1.0, 0.7)), (1.0, 0.0, 0.7), atol=1e-12)
    pts = np.random.default_rng(1).normal(size=(5, 3))
    np.testing.assert_allclose(map_to_base_point(base, base_to_map_point(base, pts)), pts, atol=1e-12)
    np.testing.assert_allclose(base_to_map_vector(base, (1.0, 0.0, 0.0)), (0.0, 1.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(map_to_base_vector(base, (0.0, 1.0, 0.0)), (1.0, 0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(map_to_base_matrix(base) @ base_to_map_matrix(base), np.eye(4), atol=1e-12)


@pytest.mark.parametrize("rpy", [(0, 0, 0), (0.3, -0.2, 2.5), (math.pi, 0.1, -1.0), (0.0, math.pi / 2, 0.4)])
def test_quaternions(rpy):
    R = rpy_matrix(*rpy)
    q = quaternion_of_matrix(R)
    assert np.linalg.norm(q) == pytest.approx(1.0)
    np.testing.assert_allclose(matrix_of_quaternion(q), R, atol=1e-12)
    np.testing.assert_allclose(matrix_of_quaternion(np.array(q) * 3.0), R, atol=1e-12)
    with pytest.raises(ValueError):
        matrix_of_quaternion((0.0, 0.0, 0.0, 0.0))
