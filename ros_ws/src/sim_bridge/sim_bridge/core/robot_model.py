"""The navgrasp robot, described once: dimensions, masses and limits -> URDF text.

Pure Python (no ROS, no pybullet). The URDF is generated from the named constants
below so that inertias always match the geometry they belong to (box and cylinder
formulas), and every number that other code relies on (wheel radius, track, camera
mount) is read from ``RobotGeometry`` instead of being repeated. The geometry and the
joint and link names are navgrasp_common's (``navgrasp_common.core.robot_geometry``,
``navgrasp_common.core.robot_names``: nodes and evaluation read them without the
simulator), re-exported here.

Frames follow REP 103 and DESIGN.md section 3: ``base_link`` is the chassis centre
projected on the floor, x forward, z up.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Tuple

from navgrasp_common.core import robot_names as _names
from navgrasp_common.core.robot_geometry import DEFAULT_GEOMETRY, JointLimit, RobotGeometry  # noqa: F401 (re-exported)

# --- joint and link names (DESIGN.md section 3), defined in navgrasp_common -----------
WHEEL_JOINTS = _names.WHEEL_JOINTS
LEFT_WHEELS = _names.LEFT_WHEELS
RIGHT_WHEELS = _names.RIGHT_WHEELS
LIFT_JOINT = _names.LIFT_JOINT
ARM_JOINTS = _names.ARM_JOINTS
TRAJECTORY_JOINTS = _names.TRAJECTORY_JOINTS
FINGER_JOINTS = _names.FINGER_JOINTS
GRIPPER_LINKS = _names.GRIPPER_LINKS
TCP_LINK = _names.TCP_LINK
CAMERA_LINK = _names.CAMERA_LINK
CAMERA_OPTICAL_FRAME = _names.CAMERA_OPTICAL_FRAME
LIDAR_LINK = _names.LIDAR_LINK
IMU_LINK = _names.IMU_LINK


# Pure frames get a token mass: pybullet would give a link without <inertial> 1 kg.
FRAME_INERTIA = (1e-3, (1e-7, 1e-7, 1e-7))


# --- inertia of primitive solids --------------------------------------------------
def box_inertia(mass: float, size: Tuple[float, float, float]) -> Tuple[float, float, float]:
    """Principal moments (ixx, iyy, izz) of a solid box, kg m^2."""
    x, y, z = size
    k = mass / 12.0
    return (k * (y * y + z * z), k * (x * x + z * z), k * (x * x + y * y))


def cylinder_inertia(mass: float, radius: float, length: float) -> Tuple[float, float, float]:
    """Principal moments of a solid cylinder whose axis is z, kg m^2."""
    side = mass * (3 * radius * radius + length * length) / 12.0
    return (side, side, 0.5 * mass * radius * radius)


# --- URDF text ----------------------------------------------------------------------
def _f(v: float) -> str:
    return f"{v:.6g}"


def _xyz(v) -> str:
    return " ".join(_f(x) for x in v)


@dataclass
class _Urdf:
    parts: List[str] = field(default_factory=list)

    def link(self, name: str, mass: float = 0.0, inertia=(0.0, 0.0, 0.0), com=(0, 0, 0),
             shape: str = "", shape_xyz=(0, 0, 0), shape_rpy=(0, 0, 0),
             color: str = "grey", collide: bool = True, collision: str = "") -> None:
        body = [f'  <link name="{name}">']
        if mass > 0:
            body.append(
                f'    <inertial><origin xyz="{_xyz(com)}" rpy="0 0 0"/><mass value="{_f(mass)}"/>'
                f'<inertia ixx="{_f(inertia[0])}" ixy="0" ixz="0" iyy="{_f(inertia[1])}" iyz="0"'
                f' izz="{_f(inertia[2])}"/></inertial>')
        if shape:
            origin = f'<origin xyz="{_xyz(shape_xyz)}" rpy="{_xyz(shape_rpy)}"/>'
            body.append(f'    <visual>{origin}<geometry>{shape}</geometry>'
                        f'<material name="{color}"/></visual>')
            if collide:
                body.append(f'    <collision>{origin}<geometry>{shape}</geometry></collision>')
        if collision:
            body.append(f'    <collision><origin xyz="0 0 0" rpy="0 0 0"/>'
                        f'<geometry>{collision}</geometry></collision>')
        body.append("  </link>")
        self.parts.append("\n".join(body))

    def joint(self, name: str, kind: str, parent: str, child: str, xyz=(0, 0, 0), rpy=(0, 0, 0),
              axis=(0, 0, 1), limit: JointLimit | None = None, damping: float = 0.0) -> None:
        text = [f'  <joint name="{name}" type="{kind}">',
                f'    <parent link="{parent}"/><child link="{child}"/>',
                f'    <origin xyz="{_xyz(xyz)}" rpy="{_xyz(rpy)}"/>']
        if kind != "fixed":
            text.append(f'    <axis xyz="{_xyz(axis)}"/>')
            text.append(f'    <dynamics damping="{_f(damping)}" friction="0"/>')
        if limit is not None:
            bounds = "" if kind == "continuous" else \
                f'lower="{_f(limit.lower)}" upper="{_f(limit.upper)}" '
            text.append(f'    <limit {bounds}effort="{_f(limit.effort)}" '
                        f'velocity="{_f(limit.velocity)}"/>')
        text.append("  </joint>")
        self.parts.append("\n".join(text))


def _box(size) -> str:
    return f'<box size="{_xyz(size)}"/>'


def _cyl(radius: float, length: float) -> str:
    return f'<cylinder radius="{_f(radius)}" length="{_f(length)}"/>'


def build_urdf(g: RobotGeometry = DEFAULT_GEOMETRY) -> str:
    """URDF text of the robot described by ``g``.

    Joint order matters: the four wheels come first, so pybullet gives them indices 0-3.
    """
    u = _Urdf()
    bx, by, bz = g.base_size
    u.link("base_link", g.base_mass, box_inertia(g.base_mass, g.base_size),
           com=(0, 0, g.base_height), shape=_box(g.base_size), shape_xyz=(0, 0, g.base_height),
           color="dark")
    half_track = g.wheel_track / 2.0
    for name in WHEEL_JOINTS:
        sx = 1.0 if name[0] == "F" else -1.0
        sy = 1.0 if name[1] == "L" else -1.0
        link = f"wheel_{name}_link"
        ixx, iyy, izz = cylinder_inertia(g.wheel_mass, g.wheel_radius, g.wheel_width)
        # the cylinder axis is the link's y axis: swap the axial moment into iyy
        # visual: the real cylinder; collision: a sphere of the same radius, whose single
        # contact point under the axle is stable (cylinder-on-box contacts jump between
        # the rims and make a four-wheel skid-steer base rock and stick-slip)
        u.link(link, g.wheel_mass, (ixx, izz, iyy), shape=_cyl(g.wheel_radius, g.wheel_width),
               shape_rpy=(math.pi / 2, 0, 0), color="black", collide=False,
               collision=f'<sphere radius="{_f(g.wheel_radius)}"/>')
        u.joint(name, "continuous", "base_link", link,
                xyz=(sx * g.wheel_x, sy * half_track, g.base_height), axis=(0, 1, 0),
                limit=g.wheel_limit, damping=0.05)

    tx, ty, tz = g.torso_size
    torso_z0 = g.base_height + bz / 2.0  # torso stands on the chassis top
    u.link("torso_link", g.torso_mass, box_inertia(g.torso_mass, g.torso_size),
           com=(0, 0, tz / 2), shape=_box(g.torso_size), shape_xyz=(0, 0, tz / 2), color="grey")
    u.joint("torso_joint", "fixed", "base_link", "torso_link", xyz=(0, 0, torso_z0))

    u.link(LIDAR_LINK, 0.2, cylinder_inertia(0.2, 0.06, 0.04), shape=_cyl(0.06, 0.04),
           color="dark", collide=False)
    u.joint("lidar_joint", "fixed", "torso_link", LIDAR_LINK, xyz=(0, 0, g.lidar_height - torso_z0))
    u.link(CAMERA_LINK, 0.1, box_inertia(0.1, (0.03, 0.1, 0.03)), shape=_box((0.03, 0.1, 0.03)),
           color="dark", collide=False)
    cx, cy, cz = g.camera_xyz
    u.joint("camera_joint", "fixed", "torso_link", CAMERA_LINK, xyz=(cx, cy, cz - torso_z0),
            rpy=(0, g.camera_pitch, 0))
    u.link(CAMERA_OPTICAL_FRAME, *FRAME_INERTIA)
    u.joint("camera_optical_joint", "fixed", CAMERA_LINK, CAMERA_OPTICAL_FRAME,
            rpy=(-math.pi / 2, 0, -math.pi / 2))
    u.link(IMU_LINK, *FRAME_INERTIA)
    u.joint("imu_joint", "fixed", "base_link", IMU_LINK, xyz=g.imu_xyz)

    cxs, cys, czs = g.carriage_size
    u.link("lift_link", g.carriage_mass, box_inertia(g.carriage_mass, g.carriage_size),
           shape=_box(g.carriage_size), color="orange")
    u.joint(LIFT_JOINT, "prismatic", "torso_link", "lift_link",
            xyz=(tx / 2 + cxs / 2, 0, g.lift_base_z - torso_z0), axis=(0, 0, 1),
            limit=g.lift_limit, damping=5.0)

    lim = dict(zip(ARM_JOINTS, g.arm_limits))
    r, h = g.arm_base_radius, g.arm_base_length
    u.link("arm_base_link", g.arm_base_mass, cylinder_inertia(g.arm_base_mass, r, h),
           shape=_cyl(r, h), color="grey")
    u.joint("arm_base_joint", "revolute", "lift_link", "arm_base_link",
            xyz=(cxs / 2 + r, 0, 0), axis=(0, 0, 1), limit=lim["arm_base_joint"], damping=0.5)

    s = g.link_section
    chain = (("shoulder_joint", "arm_base_link", "upper_arm_link", (r, 0, 0),
              g.upper_arm_length, g.upper_arm_mass),
             ("elbow_joint", "upper_arm_link", "forearm_link", (g.upper_arm_length, 0, 0),
              g.forearm_length, g.forearm_mass),
             ("wrist_pitch_joint", "forearm_link", "wrist_link", (g.forearm_length, 0, 0),
              g.wrist_length, g.wrist_mass))
    for joint, parent, child, xyz, length, mass in chain:
        size = (length, s, s)
        u.link(child, mass, box_inertia(mass, size), com=(length / 2, 0, 0), shape=_box(size),
               shape_xyz=(length / 2, 0, 0), color="orange" if child != "wrist_link" else "grey")
        u.joint(joint, "revolute", parent, child, xyz=xyz, axis=(0, 1, 0), limit=lim[joint],
                damping=0.5)

    px, py, pz = g.palm_size
    u.link("gripper_base_link", g.palm_mass, box_inertia(g.palm_mass, g.palm_size),
           com=(px / 2, 0, 0), shape=_box(g.palm_size), shape_xyz=(px / 2, 0, 0), color="dark")
    u.joint("wrist_roll_joint", "revolute", "wrist_link", "gripper_base_link",
            xyz=(g.wrist_length, 0, 0), axis=(1, 0, 0), limit=lim["wrist_roll_joint"],
            damping=0.1)
    fx, fy, fz = g.finger_size
    for side, sign in (("left", 1.0), ("right", -1.0)):
        link = f"{side}_finger_link"
        # finger frame at the pad's inner face when open; the pad box lies outside it
        u.link(link, g.finger_mass, box_inertia(g.finger_mass, g.finger_size),
               com=(fx / 2, sign * fy / 2, 0), shape=_box(g.finger_size),
               shape_xyz=(fx / 2, sign * fy / 2, 0), color="grey")
        u.joint(f"{side}_finger_joint", "prismatic", "gripper_base_link", link,
                xyz=(px, sign * g.finger_open_gap / 2, 0), axis=(0, -sign, 0),
                limit=g.finger_limit, damping=1.0)
    u.link(TCP_LINK, *FRAME_INERTIA)
    u.joint("gripper_grasp_joint", "fixed", "gripper_base_link", TCP_LINK,
            xyz=(g.tcp_offset, 0, 0))

    materials = "\n".join(
        f'  <material name="{n}"><color rgba="{c}"/></material>' for n, c in (
            ("dark", "0.2 0.2 0.22 1"), ("black", "0.05 0.05 0.05 1"),
            ("grey", "0.6 0.6 0.62 1"), ("orange", "0.9 0.5 0.1 1")))
    return ('<?xml version="1.0"?>\n<robot name="navgrasp_robot">\n' + materials + "\n"
            + "\n".join(u.parts) + "\n</robot>\n")
