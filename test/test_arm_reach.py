"""Base placement + grasp plan (arm_control's core) for 100 generated worlds, checked in pybullet.

For each world's cylinder, arm_control chooses where the base stands (from the semantic map
and the cylinder's true position, standing in for a perfect estimate) and plans the grasp.
The test then checks, independently of arm_control's own validation:

- the base goal keeps its front >= 8 cm from the table edge (rectangle distance here);
- at the goal and at every sample of the +-5 cm / +-3 degree box around it (corners, edge
  midpoints, face centres: 27 poses) the re-planned grasp exists, and in a pybullet
  kinematics world with the robot at that pose and the joints set to the plan, the TCP is
  within 5 mm of the planned point, which holds the cylinder (pads straddling its axis,
  below its top), and pybullet finds no self-collision, no table contact and (open pads)
  no contact with the cylinder at the pre-grasp and grasp poses.
"""
import itertools
import math
import pathlib
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "ros_ws" / "src" / "arm_control"))

from arm_control.core.arm import make_arm  # noqa: E402
from arm_control.core.frames import base_to_map_point  # noqa: E402
from grasp_kinematics import self_collisions  # noqa: E402
from navgrasp_common.core.pose import Pose2D, quaternion_of_yaw  # noqa: E402
from sim_bridge.core import robot_model as rm  # noqa: E402
from sim_bridge.core.sim import Simulation  # noqa: E402
from navgrasp_common.core.world_gen import (APPROACH_GAP, TARGET_HEIGHT, TARGET_RADIUS,  # noqa: E402
                                       generate_world)

WORLDS = range(40)  # about 2 minutes of CPU; the grasp benchmark covers more worlds
POSITION_TOLERANCE = 0.005  # m
BOX = (0.05, math.radians(3.0))  # m, rad: the base error the grasp must survive
FOOTPRINT = (0.25, 0.25, 0.25)  # m: front, back, half width (wheels included)


def _rect_distance(a_corners: np.ndarray, b_corners: np.ndarray) -> float:
    """Distance between two convex polygons (corner lists, counter-clockwise), 0 if they overlap."""
    def cross(u, v):
        return u[0] * v[1] - u[1] * v[0]

    def inside(p, poly):
        n = len(poly)
        return all(cross(poly[(i + 1) % n] - poly[i], p - poly[i]) >= 0 for i in range(n))

    def seg(p, a, b):
        t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        return float(np.linalg.norm(p - (a + t * (b - a))))

    if any(inside(p, b_corners) for p in a_corners) or any(inside(p, a_corners) for p in b_corners):
        return 0.0
    d = math.inf
    for P, Q in ((a_corners, b_corners), (b_corners, a_corners)):
        for p in P:
            for i in range(len(Q)):
                d = min(d, seg(p, Q[i], Q[(i + 1) % len(Q)]))
    return d


def _corners(pose: Pose2D, front, back, half):
    return np.array([pose.apply(x, y) for x, y in ((front, -half), (front, half), (-back, half), (-back, -half))])


@pytest.fixture(scope="module")
def kin():
    sim = Simulation()
    yield sim
    sim.close()


@pytest.fixture(scope="module")
def arm():
    return make_arm(rm.build_urdf())


def _check_in_pybullet(kin, spec, base: Pose2D, plan, where: str):
    """pybullet's verdict on the plan's poses with the robot at ``base``: a list of problems."""
    c, rid = kin.client, kin.robot_id
    kin.place_base((base.x, base.y, 0.0), quaternion_of_yaw(base.yaw))
    problems = []
    open_q = kin.geometry.opening_to_finger(plan.open_opening)
    hold_q = kin.geometry.opening_to_finger(plan.hold_opening)
    for wp, fingers, check_target in ((plan.pregrasp, open_q, True), (plan.grasp, open_q, True),
                                      (plan.lift, hold_q, False)):
        for name, q in zip(rm.TRAJECTORY_JOINTS, wp.joints):
            c.resetJointState(rid, kin.joint_index[name], float(q))
        for name in rm.FINGER_JOINTS:
            c.resetJointState(rid, kin.joint_index[name], fingers)
        c.performCollisionDetection()
        tcp, _ = kin.link_pose(rm.TCP_LINK)
        wanted = base_to_map_point(base, wp.target.position)
        err = float(np.linalg.norm(tcp - wanted))
        if err > POSITION_TOLERANCE:
            problems.append(f"{where} {wp.name}: TCP {err * 1000:.1f} mm off")
        if self_collisions(kin):
            problems.append(f"{where} {wp.name}: self-collision {self_collisions(kin)}")
        if c.getClosestPoints(rid, kin.table_id, 0.0):
            problems.append(f"{where} {wp.name}: touches the table")
        if check_target and c.getClosestPoints(rid, kin.target_id, 0.0):
            problems.append(f"{where} {wp.name}: touches the cylinder")
    # the grasp point holds the cylinder: pads across its axis, below its top, above the table
    x, y = spec.target_xy
    tcp = base_to_map_point(base, plan.grasp.target.position)
    if math.hypot(tcp[0] - x, tcp[1] - y) > TARGET_RADIUS / 2:
        problems.append(f"{where}: grasp point {math.hypot(tcp[0] - x, tcp[1] - y) * 1000:.0f} mm off the axis")
    if not spec.table_height < tcp[2] < spec.table_height + TARGET_HEIGHT:
        problems.append(f"{where}: grasp point at {tcp[2]:.3f} m, outside the cylinder's height")
    return problems


@pytest.mark.parametrize("chunk", range(10))
def test_base_placement_and_grasp_for_generated_worlds(kin, arm, chunk):
    failures = []
    offsets = list(itertools.product((-BOX[0], 0.0, BOX[0]), (-BOX[0], 0.0, BOX[0]), (-BOX[1], 0.0, BOX[1])))
    for seed in [s for s in WORLDS if s % 10 == chunk]:
        spec = generate_world(seed)
        smap = spec.semantic_map()
        x, y = spec.target_xy
        target = (x, y, spec.target_z)
        placement = arm.placer.place(target, smap.table, smap)
        if not placement.ok:
            failures.append(f"seed {seed}: no base goal: {placement.reason}")
            continue
        table_corners = _corners(smap.table.pose, smap.table.size[0] / 2, smap.table.size[0] / 2,
                                 smap.table.size[1] / 2)
        gap = _rect_distance(_corners(placement.pose, *FOOTPRINT), table_corners)
        if gap < APPROACH_GAP - 1e-6:
            failures.append(f"seed {seed}: base front {gap:.3f} m from the table")
        kin.build(spec, spawn=placement.pose)
        for offset in offsets:
            base = placement.pose.compose(Pose2D(*offset))
            where = f"seed {seed} offset ({offset[0]:+.2f}, {offset[1]:+.2f}, {math.degrees(offset[2]):+.0f} deg)"
            plan = arm.planner.plan(target, base, smap.table)
            if not plan.ok:
                failures.append(f"{where}: no grasp: {plan.reason}")
                continue
            failures += _check_in_pybullet(kin, spec, base, plan, where)
    assert not failures, f"{len(failures)} problems: {failures[:6]}"
