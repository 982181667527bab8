"""The robot's physical numbers (dimensions, masses, joint limits), described once.

Pure Python. The sim bridge builds its URDF from them
(``sim_bridge.core.robot_model.build_urdf``); evaluation code reads them (the finger
gap, for example) without the simulator. Units: m, kg, rad.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, Tuple

from .robot_names import ARM_JOINTS, FINGER_JOINTS, LIFT_JOINT, WHEEL_JOINTS


@dataclass(frozen=True)
class JointLimit:
    lower: float  # rad or m
    upper: float  # rad or m
    effort: float  # N m (revolute) or N (prismatic)
    velocity: float  # rad/s or m/s


@dataclass(frozen=True)
class RobotGeometry:
    """Every physical number of the robot. Units: m, kg, rad."""

    base_size: Tuple[float, float, float] = (0.5, 0.4, 0.1)
    base_mass: float = 40.0
    wheel_radius: float = 0.1
    wheel_width: float = 0.05
    wheel_mass: float = 1.0
    wheel_x: float = 0.15  # |x| of the axles from the base centre
    wheel_track: float = 0.45  # distance between left and right wheel centres
    wheel_friction: float = 1.5
    wheel_limit: JointLimit = JointLimit(-1e9, 1e9, effort=25.0, velocity=12.0)

    torso_size: Tuple[float, float, float] = (0.1, 0.1, 0.85)
    torso_mass: float = 6.0
    lidar_height: float = 0.30  # scan plane above the floor: below the 0.4 m cubes' tops
    lidar_min_range: float = 0.12  # the torso column the ring scanner sits on
    camera_xyz: Tuple[float, float, float] = (0.07, 0.0, 1.0)  # in base_link
    camera_pitch: float = 0.2  # rad, positive = looking down
    imu_xyz: Tuple[float, float, float] = (0.0, 0.0, 0.15)

    carriage_size: Tuple[float, float, float] = (0.05, 0.12, 0.1)
    carriage_mass: float = 1.0
    lift_base_z: float = 0.40  # carriage centre height at lift = 0
    lift_limit: JointLimit = JointLimit(0.0, 0.45, effort=300.0, velocity=0.15)

    arm_base_radius: float = 0.04
    arm_base_length: float = 0.06
    arm_base_mass: float = 0.5
    upper_arm_length: float = 0.30
    forearm_length: float = 0.25
    wrist_length: float = 0.05
    link_section: float = 0.05  # square cross-section of arm links
    upper_arm_mass: float = 0.8
    forearm_mass: float = 0.6
    wrist_mass: float = 0.2
    arm_limits: Tuple[JointLimit, ...] = (
        JointLimit(-2.0, 2.0, effort=20.0, velocity=1.2),  # arm_base (yaw)
        JointLimit(-1.7, 1.7, effort=40.0, velocity=1.2),  # shoulder (pitch, + = down)
        JointLimit(-2.6, 2.6, effort=25.0, velocity=1.5),  # elbow
        JointLimit(-1.9, 1.9, effort=10.0, velocity=2.0),  # wrist pitch
        JointLimit(-math.pi, math.pi, effort=5.0, velocity=2.5),  # wrist roll
    )

    palm_size: Tuple[float, float, float] = (0.03, 0.14, 0.04)
    palm_mass: float = 0.3
    finger_size: Tuple[float, float, float] = (0.09, 0.01, 0.03)
    finger_mass: float = 0.05
    finger_open_gap: float = 0.11  # distance between the finger pads at joint = 0
    finger_limit: JointLimit = JointLimit(0.0, 0.04, effort=30.0, velocity=0.08)
    finger_friction: float = 1.2

    @property
    def base_height(self) -> float:
        """Chassis centre above the floor (the wheel axle height)."""
        return self.wheel_radius

    @property
    def tcp_offset(self) -> float:
        """Tool centre point along the gripper x axis from the wrist roll joint."""
        return self.palm_size[0] + self.finger_size[0] / 2.0 + 0.005

    def opening_to_finger(self, opening: float) -> float:
        """Finger joint position (m, both fingers) for a pad-to-pad opening (m)."""
        q = (self.finger_open_gap - opening) / 2.0
        return min(max(q, self.finger_limit.lower), self.finger_limit.upper)

    @property
    def opening_range(self) -> Tuple[float, float]:
        """Smallest and largest pad-to-pad opening (m)."""
        return (self.finger_open_gap - 2 * self.finger_limit.upper,
                self.finger_open_gap - 2 * self.finger_limit.lower)

    def joint_limits(self) -> Dict[str, JointLimit]:
        limits = {name: self.wheel_limit for name in WHEEL_JOINTS}
        limits[LIFT_JOINT] = self.lift_limit
        limits.update(dict(zip(ARM_JOINTS, self.arm_limits)))
        limits.update({name: self.finger_limit for name in FINGER_JOINTS})
        return limits


DEFAULT_GEOMETRY = RobotGeometry()
