"""particle_filter_node: the robot's pose in the map from /scan, /joint_states, /imu.

A thin edge around :mod:`localization.core`: messages become numpy arrays and stamps
(integer ns) here and are queued in the core's :class:`Localizer`, which handles them in
stamp order. In lockstep the node processes each instant once its inputs are in (see
``navgrasp_common.lockstep``); otherwise it processes up to each scan's stamp as
the scan arrives. Publishes /localization/pose (one per scan), /localization/particles
and the map -> base_link transform on /viz/transforms. /initialpose re-initialises.
"""
from __future__ import annotations

import math
from typing import List, Optional

import numpy as np
from geometry_msgs.msg import Pose, PoseArray, PoseWithCovarianceStamped, TransformStamped
from navgrasp_common import qos
from navgrasp_common.cdr import CdrError, imu_gyro_z, imu_linear_acceleration, joint_state
from navgrasp_common.clock_guard import ClockGuard
from navgrasp_common.core.pose import quaternion_of_yaw
from navgrasp_common.core.semantic_map import SemanticMapError, parse_semantic_map
from navgrasp_common.lockstep import LockstepJoin, LockstepParticipant
from navgrasp_common.node_support import (NavgraspNode, ThrottledWarnings, quiet_publisher, spin_node,
                                          warn_incompatible_qos)
from navgrasp_common.pose_msgs import PoseRejected, map_pose_2d
from navgrasp_common.resume import ResumeFile, TextInputError
from navgrasp_common.stamps import ns_of, time_of
from sensor_msgs.msg import Imu, JointState, LaserScan
from std_msgs.msg import String

from .convert import scan_layout_problem
from .core.localizer import (Localizer, PoseOutput, pose_covariance_3x3, pose_covariance_6x6, scan_arrays,
                             wheel_velocity)
from .core.world_map import WorldMap
from .parameters import NODE_NAME, PARAMS


class ParticleFilterNode(NavgraspNode):
    def __init__(self) -> None:
        super().__init__(PARAMS)
        p = self.p
        for name, size in (("initial_pose", 3), ("initial_std", 3), ("lidar_offset", 2), ("wheel_joints", 4),
                           ("resume_std", 3)):
            if len(p[name]) != size:
                raise ValueError(f"parameter {name} needs {size} values, got {list(p[name])}")
        self.loc = Localizer(PARAMS.config(p))
        self._wheel_index: Optional[List[int]] = None
        self._wheel_names: List[bytes] = []
        self._scans = 0
        self._warnings = ThrottledWarnings(self, p["warn_throttle_s"])
        self._first_input_ns: Optional[int] = None
        self._walls = None  # the room's walls, once the semantic map came: poses outside are refused
        self._clock = ClockGuard(self, p["max_stamp_offset_s"], on_back=self._on_clock_back,
                                 warn=self._warnings.warn, on_first=self._on_first_clock)

        # QoS events: publishers have no handlers, subscriptions only the incompatible-QoS
        # warning (each handler costs every executor wait)
        quiet, warn = quiet_publisher(), warn_incompatible_qos(self)
        self.pub_pose = self.create_publisher(PoseWithCovarianceStamped, "/localization/pose", qos.RELIABLE,
                                              event_callbacks=quiet)
        self.pub_particles = self.create_publisher(PoseArray, "/localization/particles", qos.RELIABLE,
                                                   event_callbacks=quiet)
        self.pub_tf = self.create_publisher(TransformStamped, "/viz/transforms", qos.RELIABLE,
                                            event_callbacks=quiet)
        sensor_qos = qos.RELIABLE if p["reliable_inputs"] else qos.SENSOR_DATA

        def sub(msg_type, topic, callback, qos, raw=False):
            return self.create_subscription(msg_type, topic, callback, qos, event_callbacks=warn, raw=raw)

        others = [sub(String, "/semantic_map", self._on_map, qos.LATCHED),
                  sub(PoseWithCovarianceStamped, "/initialpose", self._on_initial_pose, qos.RELIABLE)]
        # /imu and /joint_states are most of the traffic: taken raw, the few fields read
        # from the CDR bytes (navgrasp_common.cdr)
        self._inputs = [sub(Imu, "/imu", self._on_imu, sensor_qos, raw=True),
                        sub(JointState, "/joint_states", self._on_joints, sensor_qos, raw=True),
                        sub(LaserScan, "/scan", self._on_scan, sensor_qos)]
        if p["lockstep"]:
            # join only when every input is matched (and stays so): the bridge starts
            # stepping once it sees our ack publisher, and no input may be missed
            self.lockstep_join = LockstepJoin(
                self, lambda: self._clock.forward_to(LockstepParticipant(
                    self, self._process, name=NODE_NAME, inputs=[*others, *self._inputs],
                    subscribe_clock=False)),
                inputs=self._inputs, settle_s=p["lockstep_join_settle_s"])
        self._resume = ResumeFile(p["resume_path"])
        self._resumed_ns: Optional[int] = self._resume_from_file()
        self.get_logger().info(f"{p['n_particles']} particles around "
                               f"{'the resume pose' if self._resumed_ns is not None else list(p['initial_pose'])}; "
                               f"yaw rate from {'gyro' if p['use_gyro'] else 'wheels'}")

    # ------------------------------------------------------------------ crash recovery
    def _resume_from_file(self) -> Optional[int]:
        """Start from the last pose a previous run of this node published (resume_path),
        its spread at least resume_std; the pose's stamp, or None (no file: initial_pose)."""
        try:
            doc = self._resume.read()
            if doc is None:
                return None
            mean = np.array([float(doc["x"]), float(doc["y"]), float(doc["yaw"])])
            cov = np.array(doc["cov"], dtype=float).reshape(3, 3)
            stamp = int(doc["stamp_ns"])
            v, w = float(doc["v"]), float(doc["omega"])
        except (TextInputError, KeyError, TypeError, ValueError) as exc:
            self.get_logger().warning(f"resume file ignored, starting from initial_pose: {str(exc).splitlines()[0]}")
            return None
        if not (np.isfinite(mean).all() and np.isfinite(cov).all() and math.isfinite(v) and math.isfinite(w)):
            self.get_logger().warning("resume file ignored (non-finite pose), starting from initial_pose")
            return None
        floor = np.square(np.asarray(self.p["resume_std"], dtype=float))
        cov = cov + np.diag(np.maximum(floor - np.diag(cov), 0.0))  # each variance at least the floor
        self.loc.resume(mean, cov, stamp, v, w)
        self.get_logger().warning(
            f"resuming from the last pose published before a restart: x={mean[0]:.3f} y={mean[1]:.3f} "
            f"yaw={mean[2]:.3f} at t={stamp / 1e9:.3f} s, moving at {v:.3f} m/s, {w:.3f} rad/s "
            f"(std {np.sqrt(np.diag(cov)).round(3).tolist()}; {self.p['resume_path']})")
        return stamp

    def _keep_for_resume(self, stamp_ns: int, mean, cov) -> None:
        v, w = self.loc.motion
        self._resume.write({"stamp_ns": int(stamp_ns), "x": float(mean[0]), "y": float(mean[1]),
                            "yaw": float(mean[2]), "cov": np.asarray(cov, dtype=float).reshape(9).tolist(),
                            "v": float(v), "omega": float(w)})

    # ------------------------------------------------------------------ inputs
    def _on_first_clock(self) -> None:
        self.loc.resets_on_stamps = False  # from now on only /clock going back resets
        now, resumed = self._clock.now_ns, self._resumed_ns
        if resumed is not None and not 0 <= now - resumed <= self.p["resume_max_age_s"] * 1e9:
            self._resumed_ns = None
            self.loc.time_went_back()
            self._warnings.warn("resume", f"resume pose of t={resumed / 1e9:.3f} s is stale at /clock "
                                          f"{now / 1e9:.3f} s (resume_max_age_s {self.p['resume_max_age_s']:g}): "
                                          "starting from initial_pose")

    def _on_clock_back(self) -> None:
        self.loc.time_went_back()
        self._warnings.warn("time", f"/clock went back to {self._clock.now_ns / 1e9:.3f} s (bag loop or "
                                    "world reset): filter reset to the initial pose")

    def _on_map(self, msg: String) -> None:
        try:
            semantic_map = parse_semantic_map(msg.data)
            world = WorldMap.from_semantic_map(semantic_map, scan_height=self.p["scan_height"])
        except SemanticMapError as exc:
            self._warnings.warn("map", f"semantic map ignored: {exc}")
            return
        self._walls = semantic_map.room.walls
        self.loc.set_map(world)
        self.get_logger().info(f"semantic map: {len(world.boxes)} obstacles in the scan plane")

    def _on_initial_pose(self, msg: PoseWithCovarianceStamped) -> None:
        try:
            pose = map_pose_2d(msg.header, msg.pose.pose, self._walls)
        except PoseRejected as exc:
            self._warnings.warn("initialpose", f"/initialpose ignored: {exc}")
            return
        mean = np.array([pose.x, pose.y, pose.yaw])
        cov = pose_covariance_3x3(msg.pose.covariance)
        if not np.isfinite(cov).all() or np.linalg.eigvalsh(cov).min() < 0:
            self._warnings.warn("initialpose", "/initialpose ignored: covariance non-finite or not "
                                      "positive semi-definite")
            return
        stamp = ns_of(msg.header.stamp)
        if stamp > 0 and not self._clock.accepts(stamp, "/initialpose"):
            return
        if stamp > 0:
            self.loc.add_initial_pose(stamp, mean, cov)  # applied in stamp order
        else:  # unstamped (typed on the command line): now
            self.loc.reset(mean, cov)
        self.get_logger().info(f"re-initialising at x={mean[0]:.3f} y={mean[1]:.3f} "
                               f"yaw={mean[2]:.3f} (std {np.sqrt(np.diag(cov)).round(3).tolist()})")

    def _on_imu(self, data: bytes) -> None:
        try:
            stamp, wz = imu_gyro_z(data)
            accel = imu_linear_acceleration(data)
        except CdrError as exc:
            self._warnings.warn("imu", f"/imu ignored: {exc}")
            return
        if not math.isfinite(wz):
            self._warnings.warn("imu", "/imu with a non-finite gyro z ignored")
            return
        if not self._clock.accepts(stamp, "/imu"):
            return
        self.loc.add_gyro(stamp, wz)
        if all(math.isfinite(a) for a in accel):
            self.loc.add_accel(stamp, accel)

    def _on_joints(self, data: bytes) -> None:
        try:
            stamp, names, velocity = joint_state(data)
        except CdrError as exc:
            self._warnings.warn("joints", f"/joint_states ignored: {exc}")
            return
        if self._wheel_index is None or names != self._wheel_names:  # (an empty first list too)
            wanted = [n.encode() for n in self.p["wheel_joints"]]
            try:
                self._wheel_index = [names.index(n) for n in wanted]
            except ValueError:
                self._warnings.warn("joints", f"/joint_states lacks wheel joints {list(self.p['wheel_joints'])}")
                return
            self._wheel_names = names
        if len(velocity) != len(names):
            self._warnings.warn("joints", "/joint_states without a velocity per joint ignored")
            return
        rates = [velocity[i] for i in self._wheel_index]
        if not all(math.isfinite(r) for r in rates):
            self._warnings.warn("joints", "/joint_states with non-finite wheel velocities ignored")
            return
        if not self._clock.accepts(stamp, "/joint_states"):
            return
        v, w = wheel_velocity(rates, self.p["wheel_radius"], self.p["wheel_track"])
        self.loc.add_wheels(stamp, v, w)

    def _on_scan(self, msg: LaserScan) -> None:
        problem = scan_layout_problem(msg)
        if problem:
            self._warnings.warn("scan", f"scan ignored: {problem}")
            return
        stamp = ns_of(msg.header.stamp)
        if not self._clock.accepts(stamp, "/scan"):
            return
        self.loc.add_scan(stamp, *scan_arrays(msg.ranges, msg.angle_min, msg.angle_increment,
                                              msg.range_min, msg.range_max))
        if not self.p["lockstep"]:
            self._process(stamp)

    # ------------------------------------------------------------------ outputs
    def _process(self, until_ns: int) -> Optional[int]:
        """Handle every input up to ``until_ns``; the stamp the filter is done up to (None:
        ``until_ns``; earlier while the inputs wait for the map)."""
        if self.loc.world is None:
            # inputs wait (in order) for the map, so the first scans weigh against it
            # whatever order the map and the first sensors arrived in; only after
            # map_wait_s of sim time without one does the filter dead-reckon
            if self._first_input_ns is None:
                self._first_input_ns = until_ns
            if until_ns - self._first_input_ns < self.p["map_wait_s"] * 1e9:
                return self._first_input_ns - 1
            self._warnings.warn("nomap", f"no /semantic_map after {self.p['map_wait_s']} s: dead reckoning only")
        for out in self.loc.process_until(until_ns):
            self._publish(out)
        for kind, text in self.loc.warnings:
            self._warnings.warn(kind, text)
        self.loc.warnings.clear()
        return None

    def _publish(self, out: PoseOutput) -> None:
        est = out.estimate
        stamp = time_of(out.stamp_ns)
        msg = PoseWithCovarianceStamped()
        msg.header.stamp, msg.header.frame_id = stamp, "map"
        _fill_pose(msg.pose.pose, est.mean)
        msg.pose.covariance = pose_covariance_6x6(est.cov)
        self.pub_pose.publish(msg)
        self._keep_for_resume(out.stamp_ns, est.mean, est.cov)
        if self.p["publish_transform"]:
            tf = TransformStamped(child_frame_id="base_link")
            tf.header.stamp, tf.header.frame_id = stamp, "map"
            tf.transform.translation.x, tf.transform.translation.y = msg.pose.pose.position.x, \
                msg.pose.pose.position.y
            tf.transform.rotation = msg.pose.pose.orientation
            self.pub_tf.publish(tf)
        n = int(self.p["particles_every_n_scans"])
        self._scans += 1
        if n > 0 and self._scans % n == 0:
            arr = PoseArray()
            arr.header.stamp, arr.header.frame_id = stamp, "map"
            cloud = self.loc.pf.particles
            step = max(1, math.ceil(len(cloud) / max(1, int(self.p["particles_max"]))))
            poses = []
            for row in cloud[::step]:
                pose = Pose()
                _fill_pose(pose, row)
                poses.append(pose)
            arr.poses = poses
            self.pub_particles.publish(arr)


def _fill_pose(pose: Pose, xyyaw) -> None:
    pose.position.x, pose.position.y = float(xyyaw[0]), float(xyyaw[1])
    _, _, pose.orientation.z, pose.orientation.w = quaternion_of_yaw(float(xyyaw[2]))


def main(args: Optional[List[str]] = None) -> None:
    spin_node(ParticleFilterNode, args, params=PARAMS)


if __name__ == "__main__":
    main()
