"""System-test setup: the harness modules are importable by name; a renderer fixture."""
import math
import os
import sys

import numpy as np
import pytest
from navgrasp_common.core.pose import quaternion_of_yaw
from navgrasp_eval.harness import use_own_domain

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
use_own_domain()  # the test's own nodes talk on the domain of the processes it starts


class Renderer:
    """One sim_bridge Simulation for the whole test session, with ground truth helpers."""

    def __init__(self):
        from sim_bridge.core.sim import SimConfig, Simulation, camera_intrinsics
        from perception.core.geometry import CameraIntrinsics
        self.sim = Simulation(SimConfig())
        cfg = self.sim.cfg.camera
        self.intrinsics = CameraIntrinsics(*camera_intrinsics(cfg), cfg.width, cfg.height)
        self.seed = None

    def build(self, seed: int):
        from navgrasp_common.core.world_gen import generate_world
        if self.seed != seed:
            self.spec = generate_world(seed)
            self.sim.build(self.spec)
            self.seed = seed
        return self.spec

    def place_facing(self, xy, distance: float, bearing: float, yaw_offset: float = 0.0):
        """Put base_link ``distance`` m from ``xy`` along ``bearing`` (rad), facing it."""
        x = xy[0] - distance * math.cos(bearing)
        y = xy[1] - distance * math.sin(bearing)
        self.sim.place_base((x, y, 0.0), quaternion_of_yaw(bearing + yaw_offset))

    def T_map_optical(self):
        """Camera optical frame -> map, computed here from the link pose (not the core)."""
        pos, quat = self.sim.link_pose("rgbd_camera_link")
        R_link = np.array(self.sim.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
        R = np.column_stack([-R_link[:, 1], -R_link[:, 2], R_link[:, 0]])  # x, y, z optical
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, pos
        return T

    def frame(self):
        f = self.sim.camera()
        return f.rgb, f.depth, self.T_map_optical()

    def truth_labels(self):
        """Per-pixel body id image from the renderer's segmentation mask (same view)."""
        import pybullet
        from sim_bridge.core import robot_model as rm
        sim, cfg = self.sim, self.sim.cfg.camera
        pos, quat = sim.link_pose(rm.CAMERA_LINK)
        rot = np.array(sim.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
        view = sim.client.computeViewMatrix(pos.tolist(), (pos + rot[:, 0]).tolist(),
                                            rot[:, 2].tolist())
        proj = sim.client.computeProjectionMatrixFOV(cfg.fov_deg, cfg.width / cfg.height,
                                                     cfg.near, cfg.far)
        _, _, _, _, seg = sim.client.getCameraImage(cfg.width, cfg.height, view, proj,
                                                    renderer=pybullet.ER_TINY_RENDERER)
        seg = np.asarray(seg).reshape(cfg.height, cfg.width)
        return np.where(seg >= 0, seg & ((1 << 24) - 1), -1)

    def body_colors(self):
        """body id -> colour name used by the segmentation ('red', 'brown', cube colours)."""
        names = {self.sim.target_id: "red", self.sim.table_id: "brown"}
        for bid, cube in zip(self.sim.cube_ids, self.spec.cubes):
            names[bid] = cube.color
        return names


@pytest.fixture(scope="session")
def renderer():
    r = Renderer()
    yield r
    r.sim.close()
