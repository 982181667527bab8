"""Camera mounting from the URDF's fixed joints, and the planar robot pose."""
import math

import numpy as np
import pytest

from perception.core.errors import InvalidInputError
from navgrasp_common.core.pose import planar_pose_matrix
from perception.core.mounting import (fixed_chain_transform, rpy_matrix,
                                      transform_from_xyz_rpy)

URDF = """<robot name="r">
  <link name="base_link"/><link name="mast"/><link name="cam"/><link name="wheel"/><link name="lift"/>
  <joint name="mast_joint" type="fixed"><parent link="base_link"/><child link="mast"/>
    <origin xyz="0.1 0 0.5" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="cam_joint" type="fixed"><parent link="mast"/><child link="cam"/>
    <origin xyz="0.2 0 0.3" rpy="0 0 0"/></joint>
  <joint name="wheel_joint" type="continuous"><parent link="base_link"/><child link="wheel"/></joint>
  <joint name="lift_joint" type="prismatic"><parent link="cam"/><child link="lift"/></joint>
</robot>"""


def test_rpy_is_fixed_axis_xyz():
    # roll then pitch then yaw about fixed axes: Rz @ Ry @ Rx
    r, p, y = 0.3, -0.2, 1.1
    def rx(a): return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    def ry(a): return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    def rz(a): return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    np.testing.assert_allclose(rpy_matrix(r, p, y), rz(y) @ ry(p) @ rx(r), atol=1e-12)


def test_chain_composes_joint_origins_by_hand():
    T = fixed_chain_transform(URDF, "base_link", "cam")
    # mast is turned 90 deg: its +x (0.2 m to the camera) is base_link's +y
    np.testing.assert_allclose(T[:3, 3], [0.1, 0.2, 0.8], atol=1e-12)
    np.testing.assert_allclose(T[:3, 0], [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(fixed_chain_transform(URDF, "base_link", "base_link"), np.eye(4))


@pytest.mark.parametrize("frame, words", [("lift", "prismatic, not fixed"), ("wheel", "continuous"),
                                          ("nowhere", "no joint leads to 'nowhere'")])
def test_moving_or_missing_chain_is_refused(frame, words):
    with pytest.raises(InvalidInputError, match=words):
        fixed_chain_transform(URDF, "base_link", frame)


NO_PARENT = ('<robot name="r"><link name="base_link"/><link name="cam"/>'
             '<joint name="cam_joint" type="fixed"><child link="cam"/></joint></robot>')


@pytest.mark.parametrize("text, words", [
    ("<robot", "not XML"), ("<model/>", "not <robot>"),
    (URDF.replace('xyz="0.2 0 0.3"', 'xyz="0.2 0"'), "needs 3 numbers"),
    (NO_PARENT, "joint 'cam_joint' has no <parent"),  # issue 16 defect 3: AttributeError before
    ("<robot>" + "<a>" * 100_000 + "</a>" * 100_000 + "</robot>", "no joint leads to 'cam'"),
    (b"\xff\xfe", "not UTF-8"), (None, "expected text")])
def test_bad_descriptions_are_refused_in_one_line(text, words):
    with pytest.raises(InvalidInputError, match=words) as err:
        fixed_chain_transform(text, "base_link", "cam")
    assert "\n" not in str(err.value)


def test_planar_pose():
    T = planar_pose_matrix(1.0, -2.0, math.pi / 2)
    np.testing.assert_allclose(T @ [1.0, 0.0, 0.5, 1.0], [1.0, -1.0, 0.5, 1.0], atol=1e-12)


def test_non_finite_mounting_is_refused():
    with pytest.raises(InvalidInputError):
        transform_from_xyz_rpy([0, 0, float("nan")], [0, 0, 0])
