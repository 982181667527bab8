"""The seed report's grasp, as a comparison baseline for the grasp benchmark.

Evaluation only, not autonomy: what the seed report (Module 6, "Motion Control &
Planning", 6.3 and the grasp sequence) describes, rebuilt for the bridge's topics.

- Grasp point: the detected centre with z = detected_z - 0.02, but at least 0.65 m;
  approach point 15 cm above it.
- Orientation fixed at roll-pitch-yaw (0, pi/2, 0) in the world, whatever the bearing.
- IK: pybullet's ``calculateInverseKinematics`` for ``gripper_base_link`` (100 iterations,
  1 mm residual threshold) on the robot at its pose, no reach check, no validation.
- Timed phases from the goal: reach above (0-3 s), reach the target (3-7 s), close (7 s+).
  The report's LIFT holds 2 s after grasping; here the lift back to the approach point
  starts at 9 s (2 s after closing), whether or not anything is held.

Not in the report, chosen here so that the bridge takes the commands: each move is one
trajectory point reached in 1 s (the seed set motor targets directly), the IK solution
clipped into the joint limits (the bridge refuses a trajectory outside them); the IK runs
on a kinematics copy of the world with the robot at its true pose (the seed's IK ran on
the simulated robot itself).
"""
from __future__ import annotations

import math
from typing import Dict, Sequence

import numpy as np
import pybullet
from builtin_interfaces.msg import Duration
from navgrasp_common.core.robot_names import TRAJECTORY_JOINTS
from sim_bridge.core.sim import Simulation
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

GRASP_Z_OFFSET = -0.02  # m below the detected centre
GRASP_Z_MIN = 0.65  # m
APPROACH_ABOVE = 0.15  # m
ORIENTATION_RPY = (0.0, math.pi / 2.0, 0.0)
IK_ITERATIONS = 100
IK_RESIDUAL = 1e-3  # m
T_ABOVE, T_TARGET, T_CLOSE, T_LIFT = 0.0, 3.0, 7.0, 9.0  # s after the goal
MOVE_S = 1.0  # s per move
OPEN, CLOSED = 0.11, 0.03  # m pad opening


def grasp_points(detected: Sequence[float]):
    """(approach, grasp) points in the world for a detected cylinder centre."""
    x, y, z = (float(v) for v in detected)
    grasp = np.array([x, y, max(z + GRASP_Z_OFFSET, GRASP_Z_MIN)])
    return grasp + np.array([0.0, 0.0, APPROACH_ABOVE]), grasp


class SeedIk:
    """pybullet IK as the seed ran it, on a kinematics copy of the world."""

    def __init__(self, spec) -> None:
        self.sim = Simulation()
        self.sim.build(spec)
        c, rid = self.sim.client, self.sim.robot_id
        self.movable = [j for j in range(c.getNumJoints(rid)) if c.getJointInfo(rid, j)[2] != pybullet.JOINT_FIXED]
        self.names = [c.getJointInfo(rid, j)[1].decode() for j in self.movable]

    def close(self) -> None:
        self.sim.close()

    def solve(self, odom, point) -> Dict[str, float]:
        """Lift and arm joints (clipped into their limits) for the gripper base at ``point``."""
        sim, p = self.sim, odom.pose.pose
        sim.place_base((p.position.x, p.position.y, p.position.z),
                       (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w))
        c = sim.client
        sol = c.calculateInverseKinematics(sim.robot_id, sim.link_index["gripper_base_link"], list(point),
                                           c.getQuaternionFromEuler(ORIENTATION_RPY),
                                           maxNumIterations=IK_ITERATIONS, residualThreshold=IK_RESIDUAL)
        out = {}
        for name, q in zip(self.names, sol):
            if name in TRAJECTORY_JOINTS:
                lim = sim.limits[name]
                out[name] = float(np.clip(q, lim.lower, lim.upper))
        return out


def trajectory(joints: Dict[str, float], stamp) -> JointTrajectory:
    msg = JointTrajectory(joint_names=list(TRAJECTORY_JOINTS))
    msg.header.stamp = stamp
    msg.points = [JointTrajectoryPoint(positions=[joints[n] for n in TRAJECTORY_JOINTS],
                                       time_from_start=Duration(sec=int(MOVE_S),
                                                                nanosec=int((MOVE_S % 1) * 1e9)))]
    return msg
