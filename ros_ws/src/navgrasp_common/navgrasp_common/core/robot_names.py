"""The robot's joint, link and frame names (DESIGN.md section 3): one definition for the
simulator that builds the URDF and for every package that reads its topics.

Pure Python, no ROS.
"""
from __future__ import annotations

from typing import Tuple

WHEEL_JOINTS: Tuple[str, ...] = ("FL", "FR", "BL", "BR")  # pybullet indices 0-3
LEFT_WHEELS: Tuple[str, ...] = ("FL", "BL")
RIGHT_WHEELS: Tuple[str, ...] = ("FR", "BR")
LIFT_JOINT = "lift_joint"
ARM_JOINTS: Tuple[str, ...] = (
    "arm_base_joint", "shoulder_joint", "elbow_joint", "wrist_pitch_joint", "wrist_roll_joint")
TRAJECTORY_JOINTS: Tuple[str, ...] = (LIFT_JOINT,) + ARM_JOINTS  # what a JointTrajectory drives
FINGER_JOINTS: Tuple[str, ...] = ("left_finger_joint", "right_finger_joint")
GRIPPER_LINKS: Tuple[str, ...] = ("gripper_base_link", "left_finger_link", "right_finger_link")
TCP_LINK = "gripper_grasp_link"  # tool centre point, midway between the finger pads
CAMERA_LINK = "rgbd_camera_link"
CAMERA_OPTICAL_FRAME = "rgbd_camera_optical_frame"
LIDAR_LINK = "lidar_link"
IMU_LINK = "imu_link"
