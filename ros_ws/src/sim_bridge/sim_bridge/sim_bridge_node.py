"""sim_bridge_node: owns the PyBullet world and is the robot's hardware on ROS 2.

Publishes /clock, camera, /scan, /imu, /joint_states, /gripper/touch, the robot
description, the semantic map, ground truth (evaluation only), /viz/transforms_static (the
fixed sensor frames, latched) and /diagnostics; takes /cmd_vel, /arm_controller/joint_trajectory and
/gripper_controller/command; serves /sim/reset. See DESIGN.md sections 4-5.

The node is a thin edge: world, robot and sensors live in ``sim_bridge.core``.
"""
from __future__ import annotations

import array
import json
import math
import os
import time
from typing import Dict, List, Optional

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, TransformStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState, LaserScan
from std_msgs.msg import Bool, Float64, Header, String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import Marker, MarkerArray

from navgrasp_common import qos
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.lockstep import LockstepLeader
from navgrasp_common.node_support import NavgraspNode, NodeFatal, flush_publishers, quiet_publisher, run_node
from navgrasp_common.stamps import ns_of, time_of

from .core import robot_model as rm
from .core.commands import (CommandError, CommandSchedule, Trajectory, check_opening, check_twist,
                            parse_trajectory)
from .core.gui import GuiUnavailable, GuiWindow, gui_camera
from .core.lockstep import control_instant_step, rate_divisor
from .core.sim import Simulation, camera_intrinsics
from .core.world_edits import apply_edits, parse_world_edits
from navgrasp_common.core.world_gen import (ROOM_HALF, ROOM_HEIGHT, TABLE_LEG_SIZE, TABLE_SIZE, TABLE_TOP_THICKNESS,
                              TARGET_HEIGHT, TARGET_RADIUS, generate_world)
from .parameters import PARAMS

SENSOR_TOPICS = ("camera", "scan", "imu", "joint_states", "touch", "ground_truth", "target_pose",
                 "scene_markers",
                 "diagnostics")


def _byte_array(a: np.ndarray) -> array.array:
    """uint8[] field data; rclpy takes an array('B') without converting element by element."""
    out = array.array("B")
    out.frombytes(np.ascontiguousarray(a).tobytes())
    return out


def quat_msg(msg, q) -> None:
    """Fill a geometry_msgs Quaternion from (x, y, z, w)."""
    msg.x, msg.y, msg.z, msg.w = (float(v) for v in q)


class SimBridgeNode(NavgraspNode):
    """Steps the physics, publishes the sensors, applies the commands."""

    def __init__(self) -> None:
        super().__init__(PARAMS)
        p = self.p
        if p["mode"] not in ("lockstep", "realtime"):
            raise ValueError(f"mode must be 'lockstep' or 'realtime', not {p['mode']!r}")
        self.control_hz = int(p["control_rate_hz"])
        self.every = {name: rate_divisor(self.control_hz, p[f"{name}_rate_hz"])
                      for name in SENSOR_TOPICS}
        self.poll_every = rate_divisor(self.control_hz, p["free_run_poll_hz"])
        self.period_ns = 1_000_000_000 // self.control_hz
        if int(p["actuation_latency_steps"]) < 0:
            raise ValueError(f"actuation_latency_steps must be >= 0, got {p['actuation_latency_steps']}")
        self.latency_ns = int(p["actuation_latency_steps"]) * self.period_ns
        unknown = sorted(set(p["lockstep_followers"]) - set(p["lockstep_participants"]))
        if unknown:
            raise ValueError(f"lockstep_followers {unknown} are not in lockstep_participants")
        self.commands = CommandSchedule(self.latency_ns if p["mode"] == "lockstep" else 0)
        if p["gui"] and p["gui_rate_hz"] <= 0:
            raise ValueError(f"gui_rate_hz must be > 0, got {p['gui_rate_hz']}")
        # first, so that a machine without a display stops here (GuiUnavailable)
        self.gui: Optional[GuiWindow] = GuiWindow() if p["gui"] else None
        self._gui_next_wall = 0.0
        self._held: List[tuple] = []  # unstamped commands waiting for their sender's ack
        cfg = PARAMS.config(p)
        self.sim = Simulation(cfg)
        self.physics_hz = int(cfg.physics.rate_hz)
        if len(p["initial_arm"]) != len(rm.TRAJECTORY_JOINTS):
            raise ValueError(f"initial_arm needs {len(rm.TRAJECTORY_JOINTS)} values "
                             f"({', '.join(rm.TRAJECTORY_JOINTS)})")
        self.edits = parse_world_edits(p["world_edits"])
        self._last_error: Dict[str, float] = {}
        self.frames_skipped = 0
        self.first_instant_unix = 0.0
        self.stepping_wall_s = 0.0
        self._make_interfaces()
        self._reset_world(int(p["seed"]))

    # ------------------------------------------------------------------ wiring
    def _make_interfaces(self) -> None:
        # No default QoS-event handlers on the publishers: each adds waitables that every
        # spin of the executor walks (measured: a third of the spin cost). Subscribers of
        # these topics still report incompatible QoS on their side.
        quiet = quiet_publisher()

        def pub(msg_type, topic, qos):
            return self.create_publisher(msg_type, topic, qos, event_callbacks=quiet)

        self.pub_clock = pub(Clock, "/clock", qos.SENSOR)
        self.pub_rgb = pub(Image, "/camera/color/image_raw", qos.IMAGES)
        self.pub_depth = pub(Image, "/camera/depth/image_raw", qos.IMAGES)
        self.pub_rgb_info = pub(CameraInfo, "/camera/color/camera_info", qos.SENSOR)
        self.pub_depth_info = pub(CameraInfo, "/camera/depth/camera_info", qos.SENSOR)
        self.pub_scan = pub(LaserScan, "/scan", qos.SENSOR)
        self.pub_imu = pub(Imu, "/imu", qos.SENSOR)
        self.pub_joints = pub(JointState, "/joint_states", qos.SENSOR)
        self.pub_touch = pub(Bool, "/gripper/touch", qos.SENSOR)
        self.pub_description = pub(String, "/robot_description", qos.LATCHED)
        self.pub_map = pub(String, "/semantic_map", qos.LATCHED)
        self.pub_gt_odom = pub(Odometry, "/ground_truth/odom", qos.SENSOR)
        self.pub_gt_target = pub(PoseStamped, "/ground_truth/target_pose", qos.SENSOR)
        self.pub_gt_gripper = pub(PoseStamped, "/ground_truth/gripper_pose", qos.SENSOR)
        self.pub_gt_contacts = pub(String, "/ground_truth/contacts", qos.SENSOR)
        self.pub_tf = pub(TransformStamped, "/viz/transforms_static", qos.STATIC_FRAMES)
        self.pub_diag = pub(DiagnosticArray, "/diagnostics", qos.SENSOR)
        self.pub_scene = pub(MarkerArray, "/viz/scene", qos.SENSOR)
        commands = [self.create_subscription(TwistStamped, "/cmd_vel", self._on_cmd_vel, qos.COMMAND),
                    self.create_subscription(JointTrajectory, "/arm_controller/joint_trajectory",
                                             self._on_trajectory, qos.COMMAND),
                    self.create_subscription(Float64, "/gripper_controller/command", self._on_gripper,
                                             qos.COMMAND)]
        p = self.p
        followers = set(p["lockstep_followers"])
        follower_lead = int(round(p["lockstep_follower_lead_s"] * 1e9))
        leads = {n: (follower_lead if n in followers else self.latency_ns) for n in p["lockstep_participants"]}
        self.lockstep = LockstepLeader(self, p["lockstep_participants"], self.pub_clock,
                                       p["lockstep_timeout_s"], p["lockstep_settle_s"], leads_ns=leads,
                                       commands=commands, respawn_window_s=p["lockstep_respawn_window_s"])
        self.create_service(Trigger, "/sim/reset", self._on_reset)

    def _reset_world(self, seed: int) -> None:
        p = self.p
        spec, physical = apply_edits(generate_world(seed), self.edits)
        arm = dict(zip(rm.TRAJECTORY_JOINTS, (float(v) for v in p["initial_arm"])))
        self.sim.build(physical, Pose2D(p["spawn_x"], p["spawn_y"], p["spawn_yaw"]), arm)
        self.target_moves = list(self.edits.target_moves)
        self.target_nudges = list(self.edits.target_nudges)
        self.instant = 0
        self._contacts = (False, False, set())  # robot contacts since the last /ground_truth/contacts
        self.commands.clear()
        self._held = []
        self.trajectory: Optional[Trajectory] = None
        self.trajectory_start_ns = 0
        self.trajectory_from: Dict[str, float] = {}
        self.last_cmd_ns: Optional[int] = None
        self.cmd = (0.0, 0.0)
        self.effort_peak_total = {n: 0.0 for n in self.sim.actuated}
        path = p["initial_map_path"]
        if path:
            os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(spec.semantic_map().to_json(indent=2))
        self.pub_map.publish(String(data=spec.semantic_map().to_json()))
        self.pub_description.publish(String(data=self.sim.urdf_text))
        self.get_logger().info(
            f"world seed {seed}: table at ({spec.table.x:.2f}, {spec.table.y:.2f}, "
            f"yaw {spec.table.yaw:.2f}), {len(spec.cubes)} cubes, layout attempt {spec.attempts}; "
            f"mode {p['mode']}, participants {sorted(self.lockstep.participants) or 'none'}"
            + ("" if self.edits.empty else f"; test-only world_edits {p['world_edits']}"))
        self._publish_static_frames()
        if self.gui is not None:
            self.gui.show_world(self.sim, gui_camera((p["spawn_x"], p["spawn_y"]), physical.table))
            self.gui.update(self.sim)  # the spawn pose and the initial arm

    # ------------------------------------------------------------------ PyBullet's window
    def wait_for_gui(self) -> None:
        """With gui: wait until the window shows the world, so it shows the run from its start."""
        if self.gui is None:
            return
        if self.gui.wait_ready(self.p["gui_start_timeout_s"]):
            self.get_logger().info(f"PyBullet window open on display {os.environ.get('DISPLAY', '')}")
        else:
            self.get_logger().warning(
                f"PyBullet window not shown within gui_start_timeout_s ({self.p['gui_start_timeout_s']} s)"
                + (f": {self.gui.gone_reason}" if self.gui.gone_reason else "; going on without waiting"))

    def update_gui(self) -> None:
        """With gui: move the window's bodies to the simulation's poses, at most gui_rate_hz a
        wall second; nothing simulated depends on it."""
        gui = self.gui
        if gui is None or not gui.alive or time.monotonic() < self._gui_next_wall:
            return
        self._gui_next_wall = time.monotonic() + 1.0 / self.p["gui_rate_hz"]
        gui.update(self.sim)
        if not gui.alive:
            self.get_logger().warning(f"PyBullet window gone ({gui.gone_reason}); the run goes on without it")

    def close(self) -> None:
        """At exit: the window (its process ends), then the physics."""
        if self.gui is not None:
            self.gui.close()
        self.sim.close()

    # ------------------------------------------------------------------ loop
    @property
    def now_ns(self) -> int:
        return self.sim.step_count * 1_000_000_000 // self.physics_hz

    def advance(self) -> None:
        """Apply commands, step physics to the next control instant, check its state is
        finite (else :class:`NodeFatal`), publish what is due."""
        self._apply_commands()
        self.instant += 1
        target_step = control_instant_step(self.instant, self.physics_hz, self.control_hz)
        self.sim.step(target_step - self.sim.step_count)
        problem = self.sim.state_problem()
        if problem is not None:  # never publish it: stop, loudly
            raise NodeFatal(f"physics diverged at t={self.now_ns / 1e9:.3f} s: {problem}; stopping")
        self._publish_sensors()
        self.lockstep.publish_instant(self.now_ns)

    @property
    def finished(self) -> bool:
        d = self.p["duration_s"]
        return d > 0 and self.now_ns >= int(d * 1e9)

    # ------------------------------------------------------------------ commands
    def _throttled_error(self, key: str, text: str, warning: bool = False) -> None:
        """Log ``text`` (an error, or a warning) at most once per error_throttle_s per key."""
        now = time.monotonic()
        if now - self._last_error.get(key, -1e9) >= self.p["error_throttle_s"]:
            self._last_error[key] = now
            # two call sites: rclpy refuses a call site whose severity changes
            if warning:
                self.get_logger().warning(text)
            else:
                self.get_logger().error(text)

    def _on_cmd_vel(self, msg: TwistStamped, info) -> None:
        try:
            v, omega, note = check_twist(msg.twist.linear.x, msg.twist.angular.z,
                                         self.sim.drive.max_speed, self.sim.drive.max_turn_rate)
        except CommandError as exc:
            self._throttled_error("cmd_vel", f"/cmd_vel rejected: {exc}")
            return
        if note:
            self._throttled_error("cmd_vel_clamped", f"/cmd_vel clamped: {note}", warning=True)
        self._schedule("cmd_vel", (v, omega), ns_of(msg.header.stamp), "/cmd_vel", info)

    def _on_trajectory(self, msg: JointTrajectory, info) -> None:
        points = [(list(pt.positions), pt.time_from_start.sec + pt.time_from_start.nanosec * 1e-9)
                  for pt in msg.points]
        limits = {n: self.sim.limits[n] for n in rm.TRAJECTORY_JOINTS}
        try:
            traj = parse_trajectory(msg.joint_names, points, limits)
        except CommandError as exc:
            self._throttled_error("trajectory", f"/arm_controller/joint_trajectory rejected: {exc}")
            return
        self._schedule("trajectory", traj, ns_of(msg.header.stamp), "/arm_controller/joint_trajectory", info)

    def _on_gripper(self, msg: Float64, info) -> None:
        try:
            opening = check_opening(msg.data, self.sim.geometry.opening_range)
        except CommandError as exc:
            self._throttled_error("gripper", f"/gripper_controller/command rejected: {exc}")
            return
        self._schedule("gripper", opening, 0, "/gripper_controller/command", info)

    def _schedule(self, kind: str, value, stamp_ns: int, topic: str, info) -> None:
        """Hold a command until its instant (see CommandSchedule). A command without a stamp
        (the gripper's Float64, a header left at 0) from a lone participant publisher
        belongs to the instant of that node's next ack; from anyone else it is applied at
        the next step."""
        now = self.now_ns
        if self.p["mode"] == "lockstep" and stamp_ns <= 0:
            sender = self._participant_publisher(topic)
            if sender is not None:
                self._held.append((kind, value, sender, info["source_timestamp"]))
                return
        if self.commands.push(kind, value, stamp_ns if self.p["mode"] == "lockstep" else 0):
            self._throttled_error(f"late_{kind}", f"{topic} stamped {stamp_ns / 1e9:.3f} s arrived after its "
                                  f"instant (+{self.latency_ns / 1e9:.3f} s latency) at {now / 1e9:.3f} s: "
                                  "applied late; is its node listed among the followers?")

    def _participant_publisher(self, topic: str) -> Optional[str]:
        """The one node publishing ``topic``, if it is a lockstep participant."""
        names = {i.node_name for i in self.get_publishers_info_by_topic(topic)}
        if len(names) == 1:
            (name,) = names
            if name in self.lockstep.participants:
                return name
        return None

    def _place_held(self) -> None:
        """Schedule the held unstamped commands whose sender's ack has arrived."""
        still = []
        for kind, value, sender, sent_ns in self._held:
            instant = self.lockstep.barrier.instant_of(sender, sent_ns)
            if instant is None:
                still.append((kind, value, sender, sent_ns))
            else:
                self.commands.push(kind, value, max(instant, 1))
        self._held = still

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        seed = int(self.get_parameter("seed").value)
        try:
            self._reset_world(seed)
        except RuntimeError as exc:
            response.success, response.message = False, str(exc)
            return response
        response.success, response.message = True, f"world rebuilt for seed {seed}"
        return response

    def _apply_commands(self) -> None:
        """Apply the commands due at this instant, then the watchdog and the trajectory."""
        self._place_held()
        while self.target_moves and self.now_ns >= int(self.target_moves[0][0] * 1e9):
            _, dx, dy = self.target_moves.pop(0)
            self.sim.move_target(dx, dy)
        if self.target_nudges:
            tcp, _ = self.sim.link_pose(rm.TCP_LINK)
            centre, _ = self.sim.body_pose(self.sim.target_id)
            if float(np.linalg.norm(np.asarray(tcp) - np.asarray(centre))) < self.target_nudges[0][0]:
                _, dx, dy = self.target_nudges.pop(0)
                self.sim.move_target(dx, dy)
                self.get_logger().info(f"world_edits: target nudged by ({dx:.3f}, {dy:.3f}) m at "
                                       f"t={self.now_ns / 1e9:.2f} s")
        for kind, value in self.commands.pop_due(self.now_ns):
            if kind == "cmd_vel":
                self.cmd = value
                self.last_cmd_ns = self.now_ns
            elif kind == "trajectory":
                self.trajectory = value
                self.trajectory_start_ns = self.now_ns
                self.trajectory_from = dict(self.sim.arm_targets)
            else:
                self.sim.set_gripper_opening(value)
        timeout_ns = int(self.p["cmd_vel_timeout_s"] * 1e9)
        if self.last_cmd_ns is not None and self.now_ns - self.last_cmd_ns <= timeout_ns:
            self.sim.set_base_velocity(*self.cmd)
        else:
            self.sim.set_base_velocity(0.0, 0.0)
        if self.trajectory is not None:
            t = (self.now_ns - self.trajectory_start_ns) / 1e9
            self.sim.set_arm_targets(self.trajectory.sample(t, self.trajectory_from))
            if t >= self.trajectory.duration:
                self.trajectory = None

    # ------------------------------------------------------------------ publishing
    def _header(self, frame: str) -> Header:
        return Header(stamp=time_of(self.now_ns), frame_id=frame)

    def _due(self, name: str) -> bool:
        return self.instant % self.every[name] == 0

    def _publish_sensors(self) -> None:
        if self._due("imu"):
            self._publish_imu()
        if self._due("joint_states"):
            self._publish_joints()
        if self._due("scan"):
            self._publish_scan()
        if self._due("camera"):
            self._publish_camera()
        if self._due("touch"):
            self.pub_touch.publish(Bool(data=self.sim.touch()))
        if self.pub_gt_contacts.get_subscription_count() > 0:  # every instant, sent with the odometry
            table, walls, cubes = self.sim.robot_contacts()
            self._contacts = (self._contacts[0] or table, self._contacts[1] or walls, self._contacts[2] | set(cubes))
        if self._due("ground_truth"):
            self._publish_ground_truth()
        if self._due("target_pose"):
            self._publish_target()
        if self._due("diagnostics"):
            self._publish_diagnostics()
        if self._due("scene_markers"):
            self._publish_scene()

    def _publish_imu(self) -> None:
        r = self.sim.imu()
        msg = Imu(header=self._header(rm.IMU_LINK))
        msg.orientation_covariance[0] = -1.0  # no orientation estimate (REP 145)
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = \
            (float(v) for v in r.angular_velocity)
        msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = \
            (float(v) for v in r.linear_acceleration)
        n = self.sim.cfg.noise
        for i in (0, 4, 8):
            msg.angular_velocity_covariance[i] = n.gyro ** 2
            msg.linear_acceleration_covariance[i] = n.accel ** 2
        self.pub_imu.publish(msg)

    def _publish_joints(self) -> None:
        r = self.sim.joint_states()
        self.pub_joints.publish(JointState(header=self._header(""), name=r.names,
                                           position=r.position.tolist(),
                                           velocity=r.velocity.tolist(),
                                           effort=r.effort.tolist()))

    def _publish_scan(self) -> None:
        cfg = self.sim.cfg.lidar
        ranges = self.sim.lidar()
        inc = 2 * math.pi / cfg.beams
        self.pub_scan.publish(LaserScan(
            header=self._header(rm.LIDAR_LINK), angle_min=0.0,
            angle_max=float(inc * (cfg.beams - 1)), angle_increment=float(inc), time_increment=0.0,
            scan_time=1.0 / self.p["scan_rate_hz"], range_min=float(self.sim.geometry.lidar_min_range),
            range_max=float(cfg.range_max), ranges=ranges.astype(np.float32).tolist()))

    def _camera_info(self, header: Header) -> CameraInfo:
        cfg = self.sim.cfg.camera
        fx, fy, cx, cy = camera_intrinsics(cfg)
        return CameraInfo(header=header, width=cfg.width, height=cfg.height,
                          distortion_model="plumb_bob", d=[0.0] * 5,
                          k=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
                          r=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                          p=[fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0])

    def _publish_camera(self) -> None:
        """Render and publish the images, only while someone subscribes to them (the
        camera's noise has its own random stream: skipping frames changes no other sensor)."""
        if not (self.p["camera_render_unsubscribed"] or self.pub_rgb.get_subscription_count()
                or self.pub_depth.get_subscription_count()):
            self.frames_skipped += 1
            return
        frame = self.sim.camera()
        header = self._header(rm.CAMERA_OPTICAL_FRAME)
        h, w = frame.depth.shape
        self.pub_rgb.publish(Image(header=header, height=h, width=w, encoding="rgb8",
                                   is_bigendian=0, step=3 * w, data=_byte_array(frame.rgb)))
        self.pub_depth.publish(Image(header=header, height=h, width=w, encoding="32FC1",
                                     is_bigendian=0, step=4 * w,
                                     data=_byte_array(frame.depth.astype("<f4"))))
        info = self._camera_info(header)
        self.pub_rgb_info.publish(info)
        self.pub_depth_info.publish(info)

    def _publish_ground_truth(self) -> None:
        pos, quat = self.sim.base_pose()
        lin, ang = self.sim.base_twist()
        msg = Odometry(header=self._header("map"), child_frame_id="base_link")
        msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = \
            (float(v) for v in pos)
        quat_msg(msg.pose.pose.orientation, quat)
        msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.linear.z = \
            (float(v) for v in lin)
        msg.twist.twist.angular.x, msg.twist.twist.angular.y, msg.twist.twist.angular.z = \
            (float(v) for v in ang)
        self.pub_gt_odom.publish(msg)
        if self.pub_gt_contacts.get_subscription_count() > 0:
            table, walls, cubes = self._contacts
            names = [self.sim.spec.cubes[i].name for i in sorted(cubes)]
            self.pub_gt_contacts.publish(String(data=json.dumps(
                {"stamp": self.now_ns, "table": table, "walls": walls, "cubes": names})))
        self._contacts = (False, False, set())

    def _publish_target(self) -> None:
        pos, quat = self.sim.body_pose(self.sim.target_id)
        msg = PoseStamped(header=self._header("map"))
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in pos)
        quat_msg(msg.pose.orientation, quat)
        self.pub_gt_target.publish(msg)
        pos, quat = self.sim.link_pose(rm.TCP_LINK)
        tcp = PoseStamped(header=msg.header)
        tcp.pose.position.x, tcp.pose.position.y, tcp.pose.position.z = (float(v) for v in pos)
        quat_msg(tcp.pose.orientation, quat)
        self.pub_gt_gripper.publish(tcp)

    def _marker(self, ident: int, ns: str, shape: int, pos, quat, scale, rgba) -> Marker:
        m = Marker(header=self._header("map"), ns=ns, id=ident, type=shape, action=Marker.ADD)
        m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in pos)
        quat_msg(m.pose.orientation, quat)
        m.scale.x, m.scale.y, m.scale.z = (float(v) for v in scale)
        m.color.r, m.color.g, m.color.b, m.color.a = (float(v) for v in rgba)
        m.frame_locked = False
        return m

    def _publish_scene(self) -> None:
        """Room, table, cubes, target and robot as markers at their true poses (viewers only)."""
        spec, sim = self.sim.spec, self.sim
        box, cyl = Marker.CUBE, Marker.CYLINDER
        h = ROOM_HEIGHT / 2
        markers = [self._marker(0, "room", box, (0, 0, -0.05), (0, 0, 0, 1),
                                (2 * ROOM_HALF, 2 * ROOM_HALF, 0.1), (0.75, 0.75, 0.7, 1.0))]
        for i, (sx, sy) in enumerate(((1, 0), (-1, 0), (0, 1), (0, -1))):
            size = (0.1, 2 * ROOM_HALF, 2 * h) if sx else (2 * ROOM_HALF, 0.1, 2 * h)
            markers.append(self._marker(1 + i, "room", box, (sx * ROOM_HALF, sy * ROOM_HALF, h),
                                        (0, 0, 0, 1), size, (0.9, 0.9, 0.88, 0.3)))
        pos, quat = sim.body_pose(sim.table_id)
        t = spec.table
        top = (t.x, t.y, spec.table_height - TABLE_TOP_THICKNESS / 2)
        markers.append(self._marker(0, "table", box, top, quat, (*TABLE_SIZE, TABLE_TOP_THICKNESS),
                                    (0.55, 0.35, 0.2, 1.0)))
        for i, (lx, ly) in enumerate(spec.table_legs()):
            leg_h = spec.table_height - TABLE_TOP_THICKNESS
            markers.append(self._marker(1 + i, "table", box, (lx, ly, leg_h / 2), quat,
                                        (TABLE_LEG_SIZE, TABLE_LEG_SIZE, leg_h), (0.55, 0.35, 0.2, 1.0)))
        for i, (cube, body) in enumerate(zip(spec.cubes, sim.cube_ids)):
            pos, quat = sim.body_pose(body)
            markers.append(self._marker(i, "cubes", box, pos, quat, (cube.size,) * 3, cube.rgba))
            markers[-1].text = cube.color
        pos, quat = sim.body_pose(sim.target_id)
        markers.append(self._marker(0, "target", cyl, pos, quat,
                                    (2 * TARGET_RADIUS, 2 * TARGET_RADIUS, TARGET_HEIGHT), (0.9, 0.05, 0.05, 1.0)))
        pos, quat = sim.base_pose()
        g = sim.geometry
        markers.append(self._marker(0, "robot", box, (pos[0], pos[1], g.base_height), quat,
                                    g.base_size, (0.2, 0.2, 0.22, 1.0)))
        self.pub_scene.publish(MarkerArray(markers=markers))

    def _publish_diagnostics(self) -> None:
        window = self.sim.reset_effort_peaks()
        for n, v in window.items():
            self.effort_peak_total[n] = max(self.effort_peak_total[n], v)
        worst = max(window, key=window.get)
        violated = [n for n, v in window.items() if v > 1.0 + 1e-6]
        level = DiagnosticStatus.ERROR if violated else (
            DiagnosticStatus.WARN if window[worst] >= 0.999 else DiagnosticStatus.OK)
        text = (f"effort limit exceeded by {violated}" if violated else
                f"peak effort {window[worst]:.0%} of limit ({worst})")
        values = [KeyValue(key=f"{n}.peak_ratio", value=f"{window[n]:.4f}") for n in window]
        values += [KeyValue(key=f"{n}.peak_ratio_total", value=f"{self.effort_peak_total[n]:.4f}")
                   for n in window]
        status = DiagnosticStatus(level=level, name="sim_bridge: joint effort",
                                  hardware_id="navgrasp_robot", message=text, values=values)
        self.pub_diag.publish(DiagnosticArray(header=self._header(""), status=[status]))

    def _publish_static_frames(self) -> None:
        """Fixed sensor frames relative to their parents, from the robot model."""
        g = self.sim.geometry
        frames = [("base_link", rm.LIDAR_LINK, (0, 0, g.lidar_height), (0, 0, 0, 1)),
                  ("base_link", rm.IMU_LINK, g.imu_xyz, (0, 0, 0, 1)),
                  ("base_link", rm.CAMERA_LINK, g.camera_xyz,
                   (0, math.sin(g.camera_pitch / 2), 0, math.cos(g.camera_pitch / 2))),
                  (rm.CAMERA_LINK, rm.CAMERA_OPTICAL_FRAME, (0, 0, 0), (-0.5, 0.5, -0.5, 0.5))]
        for parent, child, xyz, q in frames:
            msg = TransformStamped(header=self._header(parent), child_frame_id=child)
            msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = \
                (float(v) for v in xyz)
            quat_msg(msg.transform.rotation, q)
            self.pub_tf.publish(msg)


def run(node: SimBridgeNode, executor) -> None:
    """The main loop (not a callback): advance, then wait for the participants (lockstep)
    or the wall clock (realtime)."""
    lockstep = node.p["mode"] == "lockstep"
    period = 1.0 / (node.control_hz * node.p["realtime_factor"])
    node.wait_for_gui()
    if lockstep:
        node.lockstep.wait_for_discovery(executor)
    node.first_instant_unix = time.time()
    started = time.monotonic()
    next_wall = started
    while rclpy.ok() and not node.finished:
        node.advance()
        node.update_gui()
        if lockstep:
            node.lockstep.wait(executor)  # acks, then the commands sent before them
            if node.instant % node.poll_every == 0:
                executor.spin_once(timeout_sec=0.0)  # services, parameters
        else:
            next_wall += period
            while True:
                remaining = next_wall - time.monotonic()
                if remaining <= 0:
                    break
                executor.spin_once(timeout_sec=remaining)
            if time.monotonic() - next_wall > 1.0:  # far behind: don't try to catch up
                next_wall = time.monotonic()
    node.stepping_wall_s = time.monotonic() - started


def write_stats(node: SimBridgeNode, path: str) -> None:
    """The run's figures for benchmarks: sim and wall time, time to the first instant,
    the wall time waited per participant, late commands, skipped camera frames."""
    lead = node.lockstep
    stats = {"sim_s": node.now_ns / 1e9, "wall_s": node.stepping_wall_s,
             "first_instant_unix": node.first_instant_unix, "instants": node.instant,
             "wait_total_s": lead.wait_total_s, "waited_s": dict(sorted(lead.waited_s.items())),
             "clock_resends": lead.resends, "lockstep_pauses": lead.pauses, "late_commands": node.commands.late,
             "camera_frames_skipped": node.frames_skipped,
             "actuation_latency_s": node.latency_ns / 1e9}
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(stats, fh, indent=2)


def main(args: Optional[List[str]] = None) -> None:
    try:
        run_node(SimBridgeNode, _run_to_the_end, args, leader=True, own_signals=True,
                 close=lambda node: node.close(), params=PARAMS)
    except GuiUnavailable as exc:  # gui:=true without a display: say so, no crash inside PyBullet
        rclpy.logging.get_logger("sim_bridge").fatal(str(exc))
        raise SystemExit(2) from None


def _run_to_the_end(node: SimBridgeNode) -> None:
    # the single-threaded executor: it spins only while the bridge waits (and for
    # services); the lockstep takes acks and commands from their subscriptions itself,
    # with their message info (rclpy's EventsExecutor cannot pass it)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    run(node, executor)
    if node.p["mode"] == "lockstep" and node.finished:
        node.lockstep.finish(executor, node.p["exit_flush_timeout_s"])  # every node done with the end
    flush_publishers(node, node.publishers, node.p["exit_flush_timeout_s"])
    lead = node.lockstep
    node.get_logger().info(
        f"finished at t={node.now_ns / 1e9:.2f} s sim time in {node.stepping_wall_s:.2f} s wall "
        f"(real-time factor {node.now_ns / 1e9 / max(node.stepping_wall_s, 1e-9):.2f}); waited "
        f"{lead.wait_total_s:.2f} s for acks"
        + (": " + ", ".join(f"{n} {w:.2f} s" for n, w in sorted(lead.waited_s.items())) if lead.waited_s else "")
        + (f"; {node.commands.late} commands late" if node.commands.late else ""))
    if node.p["stats_path"]:
        write_stats(node, node.p["stats_path"])

if __name__ == "__main__":
    main()
