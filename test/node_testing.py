"""Helpers of the system tests that talk to one node under test from an in-process node.

A test starts the node (``regression.start_filter``, ``start_perception`` or any
:class:`~navgrasp_common.launch.NodeProcess`), then, inside :func:`node_under_test`,
makes the publishers and subscriptions that play its inputs and take its outputs, and
waits for them to match with :func:`~navgrasp_eval.harness.wait_matched`.
"""
from __future__ import annotations

from contextlib import contextmanager

from navgrasp_common.launch import NodeProcess
from navgrasp_eval.harness import ros_node

STOP_TIMEOUT_S = 15.0  # wall s the node under test has to exit after SIGINT


@contextmanager
def node_under_test(proc: NodeProcess, name: str):
    """(node, executor) of an in-process node called ``name`` beside ``proc``. On exit
    ``proc`` is stopped (SIGINT) while that node is still up, and must exit with status 0
    (unless the body raised: then that error is what the test reports)."""
    with ros_node(name) as (node, executor):
        try:
            yield node, executor
        except BaseException:
            proc.stop(STOP_TIMEOUT_S)
            raise
        code = proc.stop(STOP_TIMEOUT_S)
        assert code == 0, f"{proc.name} exited with {code}\n{proc.log()[-3000:]}"


def rendered_view(seed: int, behind: float = 0.6) -> dict:
    """A real frame from the sim bridge's renderer: the robot ``behind`` m back from world
    ``seed``'s approach pose, facing the table. ``rgb``, ``depth`` (float32, little
    endian), ``pose`` (x, y, yaw), ``info`` (CameraInfo intrinsics, no header), ``truth``
    (the target's true centre) and ``urdf`` (the robot description)."""
    import math

    import numpy as np
    from navgrasp_common.core.pose import quaternion_of_yaw
    from sensor_msgs.msg import CameraInfo
    from sim_bridge.core import robot_model as rm
    from sim_bridge.core.sim import SimConfig, Simulation, camera_intrinsics
    from navgrasp_common.core.world_gen import generate_world
    spec = generate_world(seed)
    a = spec.approach
    pose = (a.x - behind * math.cos(a.yaw), a.y - behind * math.sin(a.yaw), a.yaw)
    sim = Simulation(SimConfig())
    try:
        sim.build(spec)
        sim.place_base((pose[0], pose[1], 0.0), quaternion_of_yaw(pose[2]))
        frame = sim.camera()
        truth, _ = sim.body_pose(sim.target_id)
        cfg = sim.cfg.camera
        fx, fy, cx, cy = camera_intrinsics(cfg)
        info = CameraInfo(width=cfg.width, height=cfg.height, k=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0])
    finally:
        sim.close()
    return {"rgb": frame.rgb, "depth": frame.depth.astype("<f4"), "pose": pose, "info": info,
            "truth": np.asarray(truth), "urdf": rm.build_urdf()}
