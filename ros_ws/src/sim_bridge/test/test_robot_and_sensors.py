import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from sim_bridge.core import robot_model as rm
from sim_bridge.core.sim import CameraConfig, Simulation, camera_intrinsics, linearize_depth
from navgrasp_common.core.world_gen import Pose2D, WorldSpec


def test_urdf_joints_limits_and_inertias():
    root = ET.fromstring(rm.build_urdf())
    joints = {j.get("name"): j for j in root.findall("joint")}
    movable = [j for j in root.findall("joint") if j.get("type") != "fixed"]
    assert [j.get("name") for j in movable[:4]] == list(rm.WHEEL_JOINTS)
    for name in rm.TRAJECTORY_JOINTS + rm.FINGER_JOINTS + rm.WHEEL_JOINTS:
        limit = joints[name].find("limit")
        assert float(limit.get("effort")) > 0 and float(limit.get("velocity")) > 0, name
    for link in root.findall("link"):
        inertial = link.find("inertial")
        assert inertial is not None, f"{link.get('name')} has no inertial (pybullet would use 1 kg)"
        i = inertial.find("inertia")
        ixx, iyy, izz = (float(i.get(k)) for k in ("ixx", "iyy", "izz"))
        assert min(ixx, iyy, izz) > 0
        # principal moments of a real body obey the triangle inequality
        assert ixx + iyy >= izz and iyy + izz >= ixx and izz + ixx >= iyy, link.get("name")
    base = next(l for l in root.findall("link") if l.get("name") == "base_link")
    assert float(base.find("inertial/mass").get("value")) == 40.0


def test_box_inertia_formula():
    assert rm.box_inertia(12.0, (1.0, 2.0, 3.0)) == pytest.approx((13.0, 10.0, 5.0))
    assert rm.cylinder_inertia(2.0, 1.0, 0.0) == pytest.approx((0.5, 0.5, 1.0))


def test_gripper_opening_mapping():
    g = rm.DEFAULT_GEOMETRY
    lo, hi = g.opening_range
    assert hi - lo == pytest.approx(0.08)  # 0.04 m travel per finger
    assert g.opening_to_finger(hi) == 0.0 and g.opening_to_finger(lo) == pytest.approx(0.04)
    assert hi > 0.08  # the 0.08 m cylinder fits between open fingers


def test_depth_linearisation_and_intrinsics():
    near, far = 0.25, 6.0
    assert linearize_depth(np.array([0.0]), near, far)[0] == pytest.approx(near)
    assert np.isinf(linearize_depth(np.array([1.0]), near, far)[0])
    z = 2.0
    buf = (far - far * near / z) / (far - near)
    assert linearize_depth(np.array([buf]), near, far)[0] == pytest.approx(z, rel=1e-6)
    fx, fy, cx, cy = camera_intrinsics(CameraConfig())
    assert fy == pytest.approx(120 / math.tan(math.radians(30)))
    assert (cx, cy) == (160.0, 119.0)  # the renderer's sampling: see camera_intrinsics


def test_principal_point_matches_the_renderer():
    """Back-projected with camera_intrinsics, a noiseless rendered depth image puts the
    floor at z = 0 without tilt (cy), and the cylinder's silhouette is centred on its
    projected axis (cx)."""
    import pybullet
    from sim_bridge.core import robot_model as rm
    sim = Simulation()
    try:
        spec = WorldSpec(seed=4, table=Pose2D(2.0, 0.0, math.pi / 2), target_offset=(0.0, 0.0), cubes=[])
        sim.build(spec, spawn=Pose2D(0.6, 0.0, 0.0))
        cfg = sim.cfg.camera
        fx, fy, cx, cy = camera_intrinsics(cfg)
        pos, quat = sim.link_pose(rm.CAMERA_LINK)
        rot = np.array(sim.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
        view = sim.client.computeViewMatrix(pos.tolist(), (pos + rot[:, 0]).tolist(), rot[:, 2].tolist())
        proj = sim.client.computeProjectionMatrixFOV(cfg.fov_deg, cfg.width / cfg.height, cfg.near, cfg.far)
        _, _, _, buf, seg = sim.client.getCameraImage(cfg.width, cfg.height, view, proj,
                                                      renderer=pybullet.ER_TINY_RENDERER)
        depth = linearize_depth(np.asarray(buf).reshape(cfg.height, cfg.width), cfg.near, cfg.far)
        seg = np.asarray(seg).reshape(cfg.height, cfg.width)
        R_opt = np.column_stack([-rot[:, 1], -rot[:, 2], rot[:, 0]])  # optical x, y, z in world
        rows, cols = np.nonzero(np.isfinite(depth) & (seg == sim.room_id))
        z = depth[rows, cols].astype(float)
        pts = np.stack([(cols - cx) / fx * z, (rows - cy) / fy * z, z], axis=1) @ R_opt.T + pos
        floor = np.abs(pts[:, 2]) < 0.05
        assert floor.sum() > 5000
        slope = np.polyfit(rows[floor], pts[floor, 2], 1)[0]
        assert abs(pts[floor, 2].mean()) < 0.002 and abs(slope) * 100 < 0.003  # m, m per 100 rows
        target = np.asarray(sim.body_pose(sim.target_id)[0])
        q = (target - pos) @ R_opt
        u_axis = fx * q[0] / q[2] + cx
        r, c = np.nonzero(seg == sim.target_id)
        centre = np.mean([(c[r == row].min() + c[r == row].max()) / 2 for row in np.unique(r)])
        assert abs(centre - u_axis) < 0.2, (centre, u_axis)
    finally:
        sim.close()


@pytest.fixture(scope="module")
def empty_room():
    sim = Simulation()
    far_table = Pose2D(-3.5, -3.5, 0.0)
    spec = WorldSpec(seed=4, table=far_table, target_offset=(0.0, 0.0), cubes=[])
    sim.build(spec, spawn=Pose2D(1.0, 0.0, 0.0))
    sim.step(240)
    yield sim
    sim.close()


def test_lidar_sees_the_wall_at_its_distance(empty_room):
    ranges = empty_room.lidar()
    assert len(ranges) == 36
    assert ranges[0] == pytest.approx(4.0, abs=0.08)  # +x wall at 5 m, robot at x = 1
    assert ranges[9] == pytest.approx(5.0, abs=0.08) or np.isinf(ranges[9])  # +y wall at 5 m
    assert np.isinf(ranges[18])  # -x wall 6 m away: no return (REP 117)


def test_imu_at_rest_reads_gravity(empty_room):
    readings = [empty_room.imu() for _ in range(50) if empty_room.step(2) is None]
    acc = np.mean([r.linear_acceleration for r in readings], axis=0)
    gyro = np.mean([r.angular_velocity for r in readings], axis=0)
    assert acc == pytest.approx([0.0, 0.0, 9.81], abs=0.05)
    assert np.abs(gyro).max() < 0.01


def test_stowed_arm_clears_lidar_plane_and_cubes(empty_room):
    sim = empty_room
    stow = dict(zip(rm.TRAJECTORY_JOINTS, (0.10, 0.0, -1.5, 2.5, 0.0, 0.0)))
    for name, q in stow.items():
        sim.client.resetJointState(sim.robot_id, sim.joint_index[name], q)
    lowest = min(sim.client.getAABB(sim.robot_id, sim.link_index[l])[0][2]
                 for l in ("upper_arm_link", "forearm_link", "wrist_link", "gripper_base_link",
                           "left_finger_link", "right_finger_link"))
    assert lowest > 0.4 > sim.geometry.lidar_height  # above the cubes and the scan plane
