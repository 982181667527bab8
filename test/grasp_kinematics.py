"""Grasp kinematics for tests: pybullet IK in a Simulation's own DIRECT client.

Used by the reach test (every spawn spot on the table is graspable from the approach pose)
and by the scripted grasp system test (IK from the ground-truth cylinder pose). Autonomy
code has its own IK in arm_control; this is the test's independent check of the robot.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import numpy as np
import pybullet

from sim_bridge.core import robot_model as rm
from navgrasp_common.core.pose import quaternion_of_yaw
from sim_bridge.core.sim import Simulation

POSITION_TOLERANCE = 0.005  # m, TCP error accepted
PREGRASP_HEIGHT = 0.10  # m, TCP above the grasp point: the open fingers clear the cylinder top
LIFT_HEIGHT = 0.10  # m


@dataclass
class IkResult:
    joints: Dict[str, float]  # lift + arm joints
    position_error: float  # m
    within_limits: bool
    self_collision: List[Tuple[str, str]]
    table_contact: bool


def _movable(sim: Simulation) -> List[int]:
    c = sim.client
    return [j for j in range(c.getNumJoints(sim.robot_id))
            if c.getJointInfo(sim.robot_id, j)[2] != pybullet.JOINT_FIXED]


def solve(sim: Simulation, tcp_xyz, approach_yaw: float, seed: Optional[Dict[str, float]] = None,
          iterations: int = 8) -> IkResult:
    """TCP at ``tcp_xyz`` (map), gripper x horizontal along ``approach_yaw``, fingers level.

    The robot in ``sim`` stays where it is; its arm joints are reset to the solution so
    contacts can be checked. Wheels are pinned by zero-width ranges.
    """
    c, rid = sim.client, sim.robot_id
    movable = _movable(sim)
    names = [c.getJointInfo(rid, j)[1].decode() for j in movable]
    lower, upper, ranges, rest = [], [], [], []
    seed = seed or {}
    for j, name in zip(movable, names):
        if name in rm.TRAJECTORY_JOINTS:
            lim = sim.limits[name]
            lower.append(lim.lower)
            upper.append(lim.upper)
            ranges.append(lim.upper - lim.lower)
            rest.append(seed.get(name, c.getJointState(rid, j)[0]))
        else:
            q = c.getJointState(rid, j)[0]
            lower.append(q)
            upper.append(q)
            ranges.append(1e-6)
            rest.append(q)
    for name, q in seed.items():
        c.resetJointState(rid, sim.joint_index[name], q)
    tcp = sim.link_index[rm.TCP_LINK]
    orientation = quaternion_of_yaw(approach_yaw)
    for _ in range(iterations):
        sol = c.calculateInverseKinematics(rid, tcp, list(tcp_xyz), orientation, lowerLimits=lower,
                                           upperLimits=upper, jointRanges=ranges, restPoses=rest,
                                           maxNumIterations=200, residualThreshold=1e-6)
        for j, name, q in zip(movable, names, sol):
            if name in rm.TRAJECTORY_JOINTS:
                c.resetJointState(rid, j, q)
    joints = {n: c.getJointState(rid, sim.joint_index[n])[0] for n in rm.TRAJECTORY_JOINTS}
    pos, _ = sim.link_pose(rm.TCP_LINK)
    err = float(np.linalg.norm(pos - np.asarray(tcp_xyz)))
    within = all(sim.limits[n].lower - 1e-6 <= q <= sim.limits[n].upper + 1e-6
                 for n, q in joints.items())
    c.performCollisionDetection()
    return IkResult(joints, err, within, self_collisions(sim),
                    bool(c.getClosestPoints(rid, sim.table_id, 0.0)))


def self_collisions(sim: Simulation) -> List[Tuple[str, str]]:
    """Pairs of robot links in contact that are not parent and child."""
    c, rid = sim.client, sim.robot_id
    parent = {j: c.getJointInfo(rid, j)[16] for j in range(c.getNumJoints(rid))}
    names = {v: k for k, v in sim.link_index.items()}
    pairs = set()
    for cp in c.getClosestPoints(rid, rid, 0.0):
        a, b = cp[3], cp[4]
        if a == b or parent.get(a) == b or parent.get(b) == a:
            continue
        pairs.add(tuple(sorted((names[a], names[b]))))
    return sorted(pairs)


def approach_yaw(sim: Simulation, target_xy) -> float:
    """Heading from the arm's yaw axis to the target."""
    pos, _ = sim.link_pose("arm_base_link")
    return math.atan2(target_xy[1] - pos[1], target_xy[0] - pos[0])


# A folded, elbow-up start for the IK: keeps the elbow above the table for near targets.
IK_SEED = {"lift_joint": 0.25, "arm_base_joint": 0.0, "shoulder_joint": -0.6,
           "elbow_joint": 1.2, "wrist_pitch_joint": -0.6, "wrist_roll_joint": 0.0}


def grasp_waypoints(sim: Simulation, target_xyz) -> Dict[str, IkResult]:
    """IK for pre-grasp, grasp and lift poses of a cylinder centred at ``target_xyz``."""
    yaw = approach_yaw(sim, target_xyz[:2])
    goal = np.asarray(target_xyz, dtype=float)
    out = {}
    seed = dict(IK_SEED)
    seed["lift_joint"] = float(np.clip(goal[2] - sim.geometry.lift_base_z, 0.0,
                                       sim.geometry.lift_limit.upper))
    for name, point in (("pregrasp", goal + np.array([0, 0, PREGRASP_HEIGHT])), ("grasp", goal),
                        ("lift", goal + np.array([0, 0, LIFT_HEIGHT]))):
        out[name] = solve(sim, point, yaw, seed)
        seed = out[name].joints
    return out
