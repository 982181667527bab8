"""The kinematic chain from URDF text: parsing, errors, forward kinematics by hand."""
import math
import re

import numpy as np
import pytest

from arm_control.core.kinematics import KinematicChain, UrdfError, parse_urdf, rpy_matrix

TCP_AT_ZERO = np.array([0.86, 0.0, 0.40])  # m: yaw axis x 0.14 + shoulder 0.04 + 0.30 + 0.25 + 0.05 + tcp 0.08
YAW_AXIS_X = 0.14  # m: torso half 0.05 + carriage 0.025 + carriage half 0.025 + arm base radius 0.04
SHOULDER = np.array([0.18, 0.0, 0.40])  # m
ELBOW = np.array([0.48, 0.0, 0.40])
WRIST = np.array([0.73, 0.0, 0.40])


def Ry(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def Rx(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def without_joint(text: str, name: str) -> str:
    return re.sub(rf'  <joint name="{name}".*?</joint>\n', "", text, flags=re.S)


def test_chain_joints_limits_and_fingers(chain):
    assert chain.joint_names == ("lift_joint", "arm_base_joint", "shoulder_joint", "elbow_joint",
                                 "wrist_pitch_joint", "wrist_roll_joint")
    np.testing.assert_allclose(chain.limits.lower, [0.0, -2.0, -1.7, -2.6, -1.9, -math.pi], atol=1e-5)
    np.testing.assert_allclose(chain.limits.upper, [0.45, 2.0, 1.7, 2.6, 1.9, math.pi], atol=1e-5)
    np.testing.assert_allclose(chain.limits.velocity, [0.15, 1.2, 1.2, 1.5, 2.0, 2.5])
    np.testing.assert_allclose(chain.limits.effort, [300, 20, 40, 25, 10, 5])
    assert chain.finger_joints == ("left_finger_joint", "right_finger_joint")
    assert chain.finger_open_gap() == pytest.approx(0.11)
    assert chain.opening_range() == pytest.approx((0.03, 0.11))
    assert chain.opening_of((0.015, 0.015)) == pytest.approx(0.08)
    assert chain.finger_positions_for(0.08) == pytest.approx({"left_finger_joint": 0.015,
                                                              "right_finger_joint": 0.015})
    assert "rgbd_camera_link" in chain.fixed_links and "left_finger_link" in chain.moving_links


def test_zero_configuration_by_hand(chain):
    F = chain.link_frames(np.zeros(6))
    expect = {"base_link": (0, 0, 0), "torso_link": (0, 0, 0.15), "lift_link": (0.075, 0, 0.40),
              "arm_base_link": (YAW_AXIS_X, 0, 0.40), "upper_arm_link": SHOULDER, "forearm_link": ELBOW,
              "wrist_link": WRIST, "gripper_base_link": (0.78, 0, 0.40), "gripper_grasp_link": TCP_AT_ZERO,
              "left_finger_link": (0.81, 0.055, 0.40), "right_finger_link": (0.81, -0.055, 0.40),
              "rgbd_camera_link": (0.07, 0, 1.0), "lidar_link": (0, 0, 0.30),
              "wheel_FL_link": (0.15, 0.225, 0.1), "wheel_BR_link": (-0.15, -0.225, 0.1)}
    for link, xyz in expect.items():
        np.testing.assert_allclose(F[link][:3, 3], xyz, atol=1e-9, err_msg=link)
    np.testing.assert_allclose(F["gripper_grasp_link"][:3, :3], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(F["rgbd_camera_link"][:3, :3], Ry(0.2), atol=1e-12)
    optical = F["rgbd_camera_optical_frame"][:3, :3]  # z forward (pitched down), x right, y down
    np.testing.assert_allclose(optical[:, 2], Ry(0.2)[:, 0], atol=1e-4)
    np.testing.assert_allclose(optical[:, 0], [0, -1, 0], atol=1e-4)
    np.testing.assert_allclose(chain.tcp_pose(np.zeros(6)), F["gripper_grasp_link"], atol=1e-12)


@pytest.mark.parametrize("angle", [-1.2, 0.4, 1.0])
def test_single_joint_rotations_by_hand(chain, angle):
    def tcp(index, value):
        q = np.zeros(6)
        q[index] = value
        return chain.tcp_pose(q)

    T = tcp(0, 0.2)  # lift
    np.testing.assert_allclose(T[:3, 3], TCP_AT_ZERO + [0, 0, 0.2], atol=1e-12)
    T = tcp(1, angle)  # yaw about the vertical axis at x = 0.14
    np.testing.assert_allclose(T[:3, 3], [YAW_AXIS_X + 0.72 * math.cos(angle), 0.72 * math.sin(angle), 0.40],
                               atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], Rz(angle), atol=1e-12)
    for index, pivot, reach in ((2, SHOULDER, 0.68), (3, ELBOW, 0.38), (4, WRIST, 0.13)):  # pitch, + = down
        T = tcp(index, angle)
        np.testing.assert_allclose(T[:3, 3], pivot + reach * np.array([math.cos(angle), 0, -math.sin(angle)]),
                                   atol=1e-12)
        np.testing.assert_allclose(T[:3, :3], Ry(angle), atol=1e-12)
    T = tcp(5, angle)  # roll about the approach: the TCP stays, the closing axis turns
    np.testing.assert_allclose(T[:3, 3], TCP_AT_ZERO, atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], Rx(angle), atol=1e-12)


def test_batch_fk_equals_single_and_jacobian_equals_finite_differences(chain):
    rng = np.random.default_rng(3)
    Q = rng.uniform(chain.limits.lower, chain.limits.upper, (5, 6))
    batch = chain.link_frames_batch(Q)
    for b, q in enumerate(Q):
        single = chain.link_frames(q)
        for i, link in enumerate(chain.links):
            np.testing.assert_allclose(batch[b, i], single[link], atol=1e-12)
        np.testing.assert_allclose(chain.tcp_pose_batch(Q)[b], single[chain.tcp_link], atol=1e-12)
        J = chain.jacobian(q)
        h = 1e-6
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = h
            d = (chain.tcp_pose(q + dq)[:3, 3] - chain.tcp_pose(q - dq)[:3, 3]) / (2 * h)
            np.testing.assert_allclose(J[:3, j], d, atol=1e-6)


def test_rpy_convention():
    np.testing.assert_allclose(rpy_matrix(0.1, 0.2, 0.3), Rz(0.3) @ Ry(0.2) @ Rx(0.1), atol=1e-12)


@pytest.mark.parametrize("edit, message", [
    (lambda t: without_joint(t, "lift_joint"), "link 'lift_link' has no parent joint"),
    (lambda t: without_joint(t, "gripper_grasp_joint"), "link 'gripper_grasp_link' has no parent joint"),
    (lambda t: t.replace('<parent link="wrist_link"/>', ""), "joint 'wrist_roll_joint': missing parent link"),
    (lambda t: t.replace('<child link="forearm_link"/>', ""), "joint 'elbow_joint': missing child link"),
    (lambda t: t.replace('<link name="gripper_grasp_link">', '<link name="tool0">'),
     "link 'gripper_grasp_link' is not defined"),
    (lambda t: re.sub(r'(<joint name="shoulder_joint".*?)<limit [^>]*/>', r"\1", t, flags=re.S),
     "joint 'shoulder_joint': missing <limit>"),
    (lambda t: t.replace('name="elbow_joint" type="revolute"', 'name="elbow_joint" type="ball"'),
     "joint 'elbow_joint': type 'ball'"),
    (lambda t: t[:200], "not XML"),
    (lambda t: "", "empty"),
    (lambda t: t.replace('<box size="0.3 0.05 0.05"/>', '<box size="0.3 0.05"/>'), "box size"),
])
def test_a_broken_urdf_raises_one_clear_error(urdf_text, edit, message):
    with pytest.raises(UrdfError, match=re.escape(message)):
        KinematicChain.from_urdf(edit(urdf_text))
    assert issubclass(UrdfError, ValueError)


def test_missing_tcp_link_is_named(urdf_text):
    with pytest.raises(UrdfError, match="no link 'tool_tip'"):
        KinematicChain.from_urdf(urdf_text, tcp_link="tool_tip")


def test_collision_primitives_are_read(urdf_text):
    model = parse_urdf(urdf_text)
    kinds = {p.link: p.kind for p in model.collisions}
    assert kinds["arm_base_link"] == "cylinder" and kinds["wheel_FL_link"] == "sphere"
    assert kinds["upper_arm_link"] == "box"
    assert "rgbd_camera_link" not in kinds  # the camera has visual geometry only
    upper = [p for p in model.collisions if p.link == "upper_arm_link"][0]
    assert upper.size == (0.3, 0.05, 0.05)
    np.testing.assert_allclose(upper.origin[:3, 3], [0.15, 0, 0])
