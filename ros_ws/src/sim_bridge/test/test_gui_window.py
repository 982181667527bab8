"""The PyBullet window's pure parts (core/gui.py): its camera sees the robot and the
table from inside the room in every world; the display check says why no window can
open; the pose records are small enough to be written whole."""
import math

import numpy as np
import pytest
from navgrasp_common.core.pose import Pose2D

from sim_bridge.core.gui import (CAMERA_WALL_CLEARANCE_M, HEADER, GuiCamera, display_problem, gui_camera,
                                 movable_joints, pose_snapshot)
from sim_bridge.core.sim import SimConfig, Simulation
from navgrasp_common.core.world_gen import ROOM_HALF, generate_world

HALF_FOV_DEG = 30.0  # the window's vertical half field of view is about this; its horizontal one wider
PIPE_BUF = 4096  # bytes: POSIX writes to a pipe up to this size are atomic


def _angle_deg(camera: GuiCamera, point) -> float:
    to = np.asarray(point, dtype=float) - camera.eye()
    cos = float(np.dot(to, camera.forward()) / np.linalg.norm(to))
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def test_yaw_convention_is_pybullets():
    # measured in the GUI: yaw 0 looks along +y, yaw 90 along -x (getDebugVisualizerCamera's forward)
    assert np.allclose(GuiCamera(5.0, 0.0, -30.0, (1, 0, 0)).forward(), (0.0, 0.866, -0.5), atol=1e-3)
    assert np.allclose(GuiCamera(5.0, 90.0, -30.0, (1, 0, 0)).forward(), (-0.866, 0.0, -0.5), atol=1e-3)


@pytest.mark.parametrize("seed", range(0, 200, 7))
def test_camera_is_inside_the_room_and_sees_robot_and_table(seed):
    table = generate_world(seed).table
    camera = gui_camera((0.0, 0.0), table)
    eye = camera.eye()
    assert np.max(np.abs(eye[:2])) <= ROOM_HALF - CAMERA_WALL_CLEARANCE_M + 1e-9, (seed, eye)
    assert eye[2] > 1.0, "the camera should look down on the scene"
    for what, point in (("robot", (0.0, 0.0, 0.3)), ("table", (table.x, table.y, 0.6))):
        assert _angle_deg(camera, point) < HALF_FOV_DEG, (seed, what, camera)


def test_camera_for_a_robot_on_the_table_centre_is_still_defined():
    camera = gui_camera((1.0, 2.0), Pose2D(1.0, 2.0, 0.0))
    assert all(math.isfinite(v) for v in (camera.distance, camera.yaw_deg, camera.pitch_deg))


def test_display_problem_names_the_missing_display():
    assert "$DISPLAY is not set" in display_problem({})
    assert "$DISPLAY is not set" in display_problem({"DISPLAY": ""})
    text = display_problem({"DISPLAY": ":999"})  # no X server there
    assert text is not None and "':999'" in text


def test_pose_record_fits_one_atomic_pipe_write():
    sim = Simulation(SimConfig())
    try:
        sim.build(generate_world(3))
        joints = movable_joints(sim.client, sim.robot_id)
        poses = pose_snapshot(sim, joints)
        assert poses.size == 7 * (2 + len(sim.cube_ids)) + len(joints)
        assert HEADER.size + poses.nbytes <= PIPE_BUF
        position, quat = sim.client.getBasePositionAndOrientation(sim.target_id)
        assert np.array_equal(poses[7:14], [*position, *quat])
    finally:
        sim.close()
