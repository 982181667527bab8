"""The PyBullet world: build it from a WorldSpec, drive the robot, read its sensors.

No ROS here. Every pybullet call goes through this instance's own ``BulletClient``, so a
kinematics-only client (IK tests) can live beside the physics one. Units are SI; angles
in radians; poses in the ``map`` frame unless a name says otherwise.
"""
from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import pybullet
from navgrasp_common.core.pose import Pose2D, quaternion_of_yaw
from pybullet_utils.bullet_client import BulletClient

from . import robot_model as rm
from .drive import DiffDrive
from navgrasp_common.core.world_gen import (CUBE_SIZE, ROOM_HALF, ROOM_HEIGHT, TABLE_HEIGHT, TABLE_LEG_SIZE,
                        TABLE_SIZE, TABLE_TOP_THICKNESS, TARGET_HEIGHT, TARGET_MASS,
                        TARGET_RADIUS, WALL_THICKNESS, WorldSpec,
                        table_leg_offsets)

GRAVITY = 9.81  # m/s^2


@dataclass
class PhysicsConfig:
    rate_hz: float = 240.0
    solver_iterations: int = 150
    erp: float = 0.8
    floor_friction: float = 0.5
    cube_friction: float = 0.5
    table_friction: float = 0.5
    target_friction: float = 1.0


@dataclass
class CameraConfig:
    width: int = 320
    height: int = 240
    fov_deg: float = 60.0  # vertical
    near: float = 0.25  # m, depth buffer near plane
    far: float = 6.0  # m, depth buffer far plane
    depth_buffer_noise: float = 0.005  # std dev on the normalised buffer, as the seed report


@dataclass
class LidarConfig:
    beams: int = 36
    range_max: float = 5.0
    noise: float = 0.02  # m


@dataclass
class NoiseConfig:
    gyro: float = 0.01  # rad/s
    accel: float = 0.05  # m/s^2
    joint_position: float = 0.002  # rad or m
    joint_velocity: float = 0.005  # rad/s or m/s


@dataclass
class SimConfig:
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    lidar: LidarConfig = field(default_factory=LidarConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    grip_force: float = 20.0  # N per finger, at most the finger effort limit
    wheel_separation_multiplier: float = 1.0  # skid-steer calibration, see README
    wheel_lateral_friction_scale: float = 0.1  # tyre scrub: friction along the axle / rolling
    geometry: rm.RobotGeometry = rm.DEFAULT_GEOMETRY


@dataclass
class CameraFrame:
    rgb: np.ndarray  # (h, w, 3) uint8
    depth: np.ndarray  # (h, w) float32 metres, +inf beyond the far plane (REP 118)


@dataclass
class ImuReading:
    angular_velocity: np.ndarray  # rad/s in imu_link
    linear_acceleration: np.ndarray  # m/s^2 in imu_link, gravity included (specific force)


@dataclass
class JointReading:
    names: List[str]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@dataclass
class SensorStreams:
    """One random stream per sensor, so that a sensor read less often (a camera frame not
    rendered because nobody subscribes) changes no other sensor's noise."""
    camera: np.random.Generator
    lidar: np.random.Generator
    imu: np.random.Generator
    joints: np.random.Generator


def _sensor_streams(seed: int) -> SensorStreams:
    children = np.random.SeedSequence([seed, 0x6E6F]).spawn(4)
    return SensorStreams(*(np.random.default_rng(c) for c in children))


def camera_intrinsics(cfg: CameraConfig) -> Tuple[float, float, float, float]:
    """(fx, fy, cx, cy) in pixels of the pinhole the renderer uses (ROS convention: pixel
    centres at integer coordinates).

    The symmetric frustum would put the principal point at ((W - 1) / 2, (H - 1) / 2),
    but pybullet's TinyRenderer samples each pixel at its corner, not its centre: measured
    on rendered frames, the cylinder's silhouette sits 0.52 px right of its projected axis
    and the floor comes out 6 mm high and tilted with those values. Its image is that of a
    pinhole at (W / 2, H / 2 - 1) (``test_robot_and_sensors.py`` checks both axes).
    """
    fy = (cfg.height / 2.0) / math.tan(math.radians(cfg.fov_deg) / 2.0)
    return fy, fy, cfg.width / 2.0, cfg.height / 2.0 - 1.0


def linearize_depth(buffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """OpenGL depth buffer in [0, 1] -> metres along the optical axis; +inf at the far plane."""
    buf = np.asarray(buffer, dtype=np.float64)
    with np.errstate(divide="ignore"):
        depth = far * near / (far - (far - near) * buf)
    depth[buf >= 1.0] = np.inf
    return depth.astype(np.float32)


class Simulation:
    """One PyBullet world with the robot in it."""

    def __init__(self, config: Optional[SimConfig] = None, urdf_dir: Optional[str] = None,
                 connection_mode: int = pybullet.DIRECT, options: str = ""):
        """``connection_mode``/``options``: the BulletClient's; the simulation itself always
        runs DIRECT (``core/gui.py`` builds a GUI copy of the world only to show it)."""
        self.cfg = config or SimConfig()
        self.geometry = self.cfg.geometry
        self.client = BulletClient(connection_mode=connection_mode, options=options)
        self.urdf_text = rm.build_urdf(self.geometry)
        self._urdf_dir = urdf_dir or tempfile.mkdtemp(prefix="navgrasp_urdf_")
        self.urdf_path = os.path.join(self._urdf_dir, "navgrasp_robot.urdf")
        with open(self.urdf_path, "w", encoding="utf-8") as fh:
            fh.write(self.urdf_text)
        self.drive = DiffDrive(self.geometry.wheel_radius,
                               self.geometry.wheel_track * self.cfg.wheel_separation_multiplier,
                               self.geometry.wheel_limit.velocity)
        self.limits = self.geometry.joint_limits()
        self.dt = 1.0 / self.cfg.physics.rate_hz
        self.spec: Optional[WorldSpec] = None
        self.rng = _sensor_streams(0)

    # ------------------------------------------------------------------ building
    def build(self, spec: WorldSpec, spawn: Pose2D = Pose2D(0.0, 0.0, 0.0),
              arm_pose: Optional[Dict[str, float]] = None) -> None:
        """(Re)build the whole world for ``spec`` and put the robot at ``spawn``."""
        c = self.client
        c.resetSimulation()
        phys = self.cfg.physics
        c.setGravity(0, 0, -GRAVITY)
        c.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSolverIterations=phys.solver_iterations,
                                    erp=phys.erp, contactERP=phys.erp, frictionERP=phys.erp,
                                    enableConeFriction=1, deterministicOverlappingPairs=1)
        self.spec = spec
        self.rng = _sensor_streams(int(spec.seed))
        self.step_count = 0
        self.room_id = self._build_room()
        self.table_id = self._build_table(spec.table)
        self.target_id = self._build_target(spec)
        self.cube_ids = [self._build_cube(cube) for cube in spec.cubes]
        self._load_robot(spawn, arm_pose or {})

    def _build_room(self) -> int:
        c = self.client
        t = WALL_THICKNESS
        floor_half = (ROOM_HALF + t, ROOM_HALF + t, t / 2)
        floor_col = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=floor_half)
        floor_vis = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=floor_half,
                                        rgbaColor=(0.75, 0.75, 0.7, 1))
        wall_halves, wall_pos = [], []
        h = ROOM_HEIGHT / 2
        for sx, sy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            half = (t / 2, ROOM_HALF + t, h) if sx else (ROOM_HALF + t, t / 2, h)
            wall_halves.append(half)
            wall_pos.append((sx * (ROOM_HALF + t / 2), sy * (ROOM_HALF + t / 2), h))
        walls_col, walls_vis = self._box_compound(wall_halves, wall_pos, (0.9, 0.9, 0.88, 1))
        room = c.createMultiBody(0, floor_col, floor_vis, basePosition=(0, 0, -t / 2),
                                 linkMasses=[0], linkCollisionShapeIndices=[walls_col],
                                 linkVisualShapeIndices=[walls_vis],
                                 linkPositions=[(0, 0, t / 2)], linkOrientations=[(0, 0, 0, 1)],
                                 linkInertialFramePositions=[(0, 0, 0)],
                                 linkInertialFrameOrientations=[(0, 0, 0, 1)],
                                 linkParentIndices=[0], linkJointTypes=[pybullet.JOINT_FIXED],
                                 linkJointAxis=[(0, 0, 1)])
        for link in (-1, 0):  # floor and walls
            c.changeDynamics(room, link, lateralFriction=self.cfg.physics.floor_friction)
        return room

    def _box_compound(self, halves, frames, rgba) -> Tuple[int, int]:
        """Collision and visual shape of boxes (half extents, centres in the body frame)."""
        n = len(halves)
        col = self.client.createCollisionShapeArray([pybullet.GEOM_BOX] * n, halfExtents=halves,
                                                    collisionFramePositions=frames)
        vis = self.client.createVisualShapeArray([pybullet.GEOM_BOX] * n, halfExtents=halves,
                                                 visualFramePositions=frames, rgbaColors=[rgba] * n)
        return col, vis

    def _build_table(self, pose: Pose2D) -> int:
        c = self.client
        top_half = (TABLE_SIZE[0] / 2, TABLE_SIZE[1] / 2, TABLE_TOP_THICKNESS / 2)
        leg_h = TABLE_HEIGHT - TABLE_TOP_THICKNESS
        leg_half = (TABLE_LEG_SIZE / 2, TABLE_LEG_SIZE / 2, leg_h / 2)
        halves = [top_half]
        frames = [(0, 0, TABLE_HEIGHT - TABLE_TOP_THICKNESS / 2)]
        for lx, ly in table_leg_offsets():
            halves.append(leg_half)
            frames.append((lx, ly, leg_h / 2))
        col, vis = self._box_compound(halves, frames, (0.55, 0.35, 0.2, 1))
        table = c.createMultiBody(0, col, vis, basePosition=(pose.x, pose.y, 0),
                                  baseOrientation=quaternion_of_yaw(pose.yaw))
        c.changeDynamics(table, -1, lateralFriction=self.cfg.physics.table_friction)
        return table

    def _build_target(self, spec: WorldSpec) -> int:
        c = self.client
        col = c.createCollisionShape(pybullet.GEOM_CYLINDER, radius=TARGET_RADIUS, height=TARGET_HEIGHT)
        vis = c.createVisualShape(pybullet.GEOM_CYLINDER, radius=TARGET_RADIUS, length=TARGET_HEIGHT,
                                  rgbaColor=(0.9, 0.05, 0.05, 1))
        x, y = spec.target_xy
        body = c.createMultiBody(TARGET_MASS, col, vis, basePosition=(x, y, spec.target_z + 0.001))
        c.changeDynamics(body, -1, lateralFriction=self.cfg.physics.target_friction,
                         spinningFriction=0.001, rollingFriction=0.0001)
        return body

    def _build_cube(self, cube) -> int:
        c = self.client
        half = (CUBE_SIZE / 2,) * 3
        col = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
        vis = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=cube.rgba)
        body = c.createMultiBody(cube.mass, col, vis, basePosition=(cube.pose.x, cube.pose.y, CUBE_SIZE / 2),
                                 baseOrientation=quaternion_of_yaw(cube.pose.yaw))
        c.changeDynamics(body, -1, lateralFriction=self.cfg.physics.cube_friction)
        return body

    def _load_robot(self, spawn: Pose2D, arm_pose: Dict[str, float]) -> None:
        c = self.client
        flags = pybullet.URDF_USE_SELF_COLLISION | pybullet.URDF_USE_INERTIA_FROM_FILE
        self.robot_id = c.loadURDF(self.urdf_path, basePosition=(spawn.x, spawn.y, 0.0),
                                   baseOrientation=quaternion_of_yaw(spawn.yaw), flags=flags)
        rid = self.robot_id
        self.joint_index: Dict[str, int] = {}
        self.link_index: Dict[str, int] = {"base_link": -1}
        for j in range(c.getNumJoints(rid)):
            info = c.getJointInfo(rid, j)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        missing = [n for n in self.limits if n not in self.joint_index]
        if missing or [self.joint_index[n] for n in rm.WHEEL_JOINTS] != [0, 1, 2, 3]:
            raise RuntimeError(f"robot URDF joints are not as expected (missing {missing})")
        # pybullet reports the root's centre-of-mass frame; keep the offset to base_link
        self._base_com_offset = np.array(c.getDynamicsInfo(rid, -1)[3])
        self.place_base((spawn.x, spawn.y, 0.0), quaternion_of_yaw(spawn.yaw))
        self.actuated = [n for n in self.limits]  # wheels, lift, arm, fingers
        self.actuated_ids = [self.joint_index[n] for n in self.actuated]
        scale = self.cfg.wheel_lateral_friction_scale
        for name in rm.WHEEL_JOINTS:
            c.changeDynamics(rid, self.joint_index[name], lateralFriction=self.geometry.wheel_friction,
                             anisotropicFriction=[1.0, scale, 1.0])
        for link in ("left_finger_link", "right_finger_link"):
            c.changeDynamics(rid, self.link_index[link], lateralFriction=self.geometry.finger_friction)
        self.gripper_link_ids = {self.link_index[n] for n in rm.GRIPPER_LINKS}
        # default: arm holds its start pose, gripper open, base braked
        start = {n: 0.0 for n in rm.TRAJECTORY_JOINTS}
        start.update(arm_pose)
        for name, q in start.items():
            c.resetJointState(rid, self.joint_index[name], q)
        self.arm_targets = dict(start)
        self.set_arm_targets(start)
        self.set_gripper_opening(self.geometry.opening_range[1])
        self.set_base_velocity(0.0, 0.0)
        self.peak_effort_ratio = {n: 0.0 for n in self.actuated}
        self._imu_prev_velocity: Optional[np.ndarray] = None
        self._imu_prev_time = 0.0
        self.imu_link = self.link_index[rm.IMU_LINK]

    def robot_contacts(self) -> Tuple[bool, bool, Tuple[int, ...]]:
        """(touches the table, touches a wall, indices of the cubes it touches) now."""
        c, r = self.client, self.robot_id
        table = bool(c.getContactPoints(bodyA=r, bodyB=self.table_id))
        walls = bool(c.getContactPoints(bodyA=r, bodyB=self.room_id, linkIndexB=0))
        cubes = tuple(i for i, body in enumerate(self.cube_ids) if c.getContactPoints(bodyA=r, bodyB=body))
        return table, walls, cubes

    def move_target(self, dx: float, dy: float) -> None:
        """Teleport the cylinder by (dx, dy) in the world frame and leave it at rest."""
        position, orientation = self.client.getBasePositionAndOrientation(self.target_id)
        self.client.resetBasePositionAndOrientation(
            self.target_id, (position[0] + dx, position[1] + dy, position[2]), orientation)
        self.client.resetBaseVelocity(self.target_id, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    def place_base(self, position, quat) -> None:
        """Teleport the robot so that base_link (not its centre of mass) is at the pose."""
        rot = np.array(self.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
        com = np.asarray(position, dtype=float) + rot @ self._base_com_offset
        self.client.resetBasePositionAndOrientation(self.robot_id, com.tolist(), list(quat))

    # ------------------------------------------------------------------ actuation
    def set_base_velocity(self, v: float, omega: float) -> Tuple[float, float]:
        """Drive the wheels for body velocity v (m/s), omega (rad/s); returns wheel rates (rad/s)."""
        left, right = self.drive.wheel_rates(v, omega)
        c, rid = self.client, self.robot_id
        force = self.geometry.wheel_limit.effort
        for name in rm.LEFT_WHEELS:
            c.setJointMotorControl2(rid, self.joint_index[name], pybullet.VELOCITY_CONTROL,
                                    targetVelocity=left, force=force)
        for name in rm.RIGHT_WHEELS:
            c.setJointMotorControl2(rid, self.joint_index[name], pybullet.VELOCITY_CONTROL,
                                    targetVelocity=right, force=force)
        return left, right

    def set_arm_targets(self, targets: Dict[str, float]) -> None:
        """Position targets for lift/arm joints; force capped at each joint's effort limit."""
        c, rid = self.client, self.robot_id
        for name, q in targets.items():
            lim = self.limits[name]
            self.arm_targets[name] = q
            c.setJointMotorControl2(rid, self.joint_index[name], pybullet.POSITION_CONTROL,
                                    targetPosition=q, force=lim.effort, maxVelocity=lim.velocity)

    def set_gripper_opening(self, opening: float) -> None:
        """Pad-to-pad opening (m); fingers squeeze with at most ``grip_force`` N each."""
        q = self.geometry.opening_to_finger(opening)
        force = min(self.cfg.grip_force, self.geometry.finger_limit.effort)
        for name in rm.FINGER_JOINTS:
            self.client.setJointMotorControl2(self.robot_id, self.joint_index[name],
                                              pybullet.POSITION_CONTROL, targetPosition=q,
                                              force=force, maxVelocity=self.geometry.finger_limit.velocity)

    # ------------------------------------------------------------------ stepping
    def step(self, n: int = 1) -> None:
        c, rid = self.client, self.robot_id
        for _ in range(n):
            c.stepSimulation()
            self.step_count += 1
            states = c.getJointStates(rid, self.actuated_ids)
            for name, st in zip(self.actuated, states):
                ratio = abs(st[3]) / self.limits[name].effort
                if ratio > self.peak_effort_ratio[name]:
                    self.peak_effort_ratio[name] = ratio

    def state_problem(self) -> Optional[str]:
        """What is not finite in the physics state (the robot's base pose and velocity, its
        joints, every body's pose), in one line; None when all is finite. A NaN or inf in
        PyBullet's state never recovers: the caller stops rather than publish it."""
        c = self.client
        pos, quat = c.getBasePositionAndOrientation(self.robot_id)
        lin, ang = c.getBaseVelocity(self.robot_id)
        for what, values in (("base position", pos), ("base orientation", quat),
                             ("base linear velocity", lin), ("base angular velocity", ang)):
            if not all(math.isfinite(v) for v in values):
                return f"robot {what} is not finite {tuple(values)}"
        for name, st in zip(self.actuated, c.getJointStates(self.robot_id, self.actuated_ids)):
            if not all(math.isfinite(v) for v in (st[0], st[1], st[3])):
                return f"joint {name} state is not finite (position {st[0]}, velocity {st[1]}, effort {st[3]})"
        for body in (self.table_id, self.target_id, *self.cube_ids):
            pos, quat = c.getBasePositionAndOrientation(body)
            if not all(math.isfinite(v) for v in (*pos, *quat)):
                return f"body {body} pose is not finite {tuple(pos)}"
        return None

    @property
    def time(self) -> float:
        return self.step_count * self.dt

    def reset_effort_peaks(self) -> Dict[str, float]:
        peaks = dict(self.peak_effort_ratio)
        self.peak_effort_ratio = {n: 0.0 for n in self.actuated}
        return peaks

    # ------------------------------------------------------------------ ground truth
    def base_pose(self) -> Tuple[np.ndarray, np.ndarray]:
        """base_link position (3,) and quaternion xyzw (4,) in map."""
        c = self.client
        com, quat = c.getBasePositionAndOrientation(self.robot_id)
        rot = np.array(c.getMatrixFromQuaternion(quat)).reshape(3, 3)
        return np.array(com) - rot @ self._base_com_offset, np.array(quat)

    def base_twist(self) -> Tuple[np.ndarray, np.ndarray]:
        """Linear velocity of base_link's origin and angular velocity, both in base_link."""
        c = self.client
        lin, ang = c.getBaseVelocity(self.robot_id)
        _, quat = c.getBasePositionAndOrientation(self.robot_id)
        rot = np.array(c.getMatrixFromQuaternion(quat)).reshape(3, 3)
        ang = np.array(ang)
        lin = np.array(lin) + np.cross(ang, -rot @ self._base_com_offset)
        return rot.T @ lin, rot.T @ ang

    def body_pose(self, body: int) -> Tuple[np.ndarray, np.ndarray]:
        pos, quat = self.client.getBasePositionAndOrientation(body)
        return np.array(pos), np.array(quat)

    def link_pose(self, link_name: str) -> Tuple[np.ndarray, np.ndarray]:
        """World pose of a robot link frame (URDF link origin)."""
        if link_name == "base_link":
            return self.base_pose()
        st = self.client.getLinkState(self.robot_id, self.link_index[link_name],
                                      computeForwardKinematics=1)
        return np.array(st[4]), np.array(st[5])

    # ------------------------------------------------------------------ sensors
    def lidar(self) -> np.ndarray:
        """36 ranges (m), counter-clockwise from lidar_link's +x; +inf where nothing is hit."""
        cfg, g = self.cfg.lidar, self.geometry
        pos, quat = self.link_pose(rm.LIDAR_LINK)
        rot = np.array(self.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
        ang = np.arange(cfg.beams) * (2 * math.pi / cfg.beams)
        dirs = np.stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)], axis=1) @ rot.T
        start = pos + dirs * g.lidar_min_range
        end = pos + dirs * cfg.range_max
        hits = self.client.rayTestBatch(start.tolist(), end.tolist())
        span = cfg.range_max - g.lidar_min_range
        ranges = np.array([g.lidar_min_range + h[2] * span if h[0] >= 0 else np.inf for h in hits])
        valid = np.isfinite(ranges)
        ranges[valid] += self.rng.lidar.normal(0.0, cfg.noise, int(valid.sum()))
        ranges[valid] = np.clip(ranges[valid], g.lidar_min_range, cfg.range_max)
        return ranges

    def camera(self) -> CameraFrame:
        cfg = self.cfg.camera
        pos, quat = self.link_pose(rm.CAMERA_LINK)
        rot = np.array(self.client.getMatrixFromQuaternion(quat)).reshape(3, 3)
        forward, up = rot[:, 0], rot[:, 2]
        view = self.client.computeViewMatrix(pos.tolist(), (pos + forward).tolist(), up.tolist())
        proj = self.client.computeProjectionMatrixFOV(cfg.fov_deg, cfg.width / cfg.height,
                                                      cfg.near, cfg.far)
        _, _, rgba, depth_buf, _ = self.client.getCameraImage(
            cfg.width, cfg.height, view, proj, renderer=pybullet.ER_TINY_RENDERER,
            flags=pybullet.ER_NO_SEGMENTATION_MASK)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(cfg.height, cfg.width, 4)[:, :, :3]
        buf = np.asarray(depth_buf, dtype=np.float64).reshape(cfg.height, cfg.width)
        noisy = np.clip(buf + self.rng.camera.normal(0.0, cfg.depth_buffer_noise, buf.shape), 0.0, 1.0)
        noisy[buf >= 1.0] = 1.0  # nothing hit stays nothing hit
        return CameraFrame(np.ascontiguousarray(rgb), linearize_depth(noisy, cfg.near, cfg.far))

    def imu(self) -> ImuReading:
        """Gyro and accelerometer in imu_link; acceleration averaged since the last call."""
        st = self.client.getLinkState(self.robot_id, self.imu_link, computeLinkVelocity=1,
                                      computeForwardKinematics=1)
        rot = np.array(self.client.getMatrixFromQuaternion(st[5])).reshape(3, 3)
        vel, ang = np.array(st[6]), np.array(st[7])
        now = self.time
        if self._imu_prev_velocity is None or now <= self._imu_prev_time:
            accel_world = np.zeros(3)
        else:
            accel_world = (vel - self._imu_prev_velocity) / (now - self._imu_prev_time)
        self._imu_prev_velocity, self._imu_prev_time = vel, now
        specific = accel_world + np.array([0.0, 0.0, GRAVITY])
        n = self.cfg.noise
        return ImuReading(rot.T @ ang + self.rng.imu.normal(0.0, n.gyro, 3),
                          rot.T @ specific + self.rng.imu.normal(0.0, n.accel, 3))

    def joint_states(self) -> JointReading:
        states = self.client.getJointStates(self.robot_id, self.actuated_ids)
        pos = np.array([s[0] for s in states])
        vel = np.array([s[1] for s in states])
        eff = np.array([s[3] for s in states])
        n = self.cfg.noise
        pos = pos + self.rng.joints.normal(0.0, n.joint_position, pos.shape)
        vel = vel + self.rng.joints.normal(0.0, n.joint_velocity, vel.shape)
        return JointReading(list(self.actuated), pos, vel, eff)

    def true_joint_positions(self, names: Sequence[str]) -> np.ndarray:
        return np.array([self.client.getJointState(self.robot_id, self.joint_index[n])[0]
                         for n in names])

    def gripper_contacts(self, body: Optional[int] = None) -> Dict[int, float]:
        """Normal force (N) summed per gripper link touching anything outside the robot."""
        forces: Dict[int, float] = {}
        kwargs = {"bodyB": body} if body is not None else {}
        for cp in self.client.getContactPoints(bodyA=self.robot_id, **kwargs):
            if cp[2] == self.robot_id or cp[3] not in self.gripper_link_ids:
                continue
            forces[cp[3]] = forces.get(cp[3], 0.0) + cp[9]
        return forces

    def touch(self, threshold: float = 0.05) -> bool:
        return any(f > threshold for f in self.gripper_contacts().values())

    def close(self) -> None:
        try:
            self.client.disconnect()
        except pybullet.error:
            pass
