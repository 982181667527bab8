"""particle_filter_node: the robot's pose in the map from /scan, /joint_states, /imu.

A thin edge around :mod:`localization.core`: messages become numpy arrays and stamps
(integer ns) here and are queued in the core's :class:`Localizer`, which handles them in
stamp order. In lockstep the node processes each instant once its inputs are in (see
``sim_bridge.lockstep_participant``); otherwise it processes up to each scan's stamp as
the scan arrives. Publishes /localization/pose (one per scan), /localization/particles
and the map -> base_link transform on /viz/transforms. /initialpose re-initialises.
"""
from __future__ import annotations

import json
import math
from typing import List, Optional

import numpy as np
from geometry_msgs.msg import Pose, PoseArray, PoseWithCovarianceStamped, TransformStamped
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data)
from sensor_msgs.msg import Imu, JointState, LaserScan
from sim_bridge.lockstep_participant import LockstepParticipant, SettledMatch, ns_of, time_of
from sim_bridge.node_support import ThrottledWarnings, quiet_publisher, spin_node, warn_incompatible_qos
from sim_bridge.params import declare_parameters
from std_msgs.msg import String

from .cdr import CdrError, imu_gyro_z, joint_state
from .core.beam_model import BeamModel
from .core.localizer import (Localizer, LocalizerConfig, PoseOutput, pose_covariance_3x3,
                             pose_covariance_6x6, scan_arrays, wheel_velocity, yaw_of_quaternion)
from .core.motion import MotionNoise
from .core.world_map import WorldMap

DESCRIPTIONS = {
    "n_particles": "Number of particles.",
    "seed": "Seed of the filter's random generator (motion noise, resampling, initialisation).",
    "initial_pose": "Initial pose [x m, y m, yaw rad] in map: the known spawn pose.",
    "initial_std": "Initial spread [x m, y m, yaw rad] (std devs) around initial_pose.",
    "resample_ess_ratio": "Resample when the effective sample size falls below this fraction of N.",
    "regularization": "After resampling, jitter each particle by this factor times the cloud's "
                      "spread (a regularised particle filter; 0: off).",
    "min_update_ess_ratio": "Temper a scan's update (likelihood^beta, beta <= 1) so that the "
                            "effective sample size stays >= this fraction of N (0: off).",
    "use_gyro": "Yaw rate from the IMU gyro (true) or from the wheel rates (false).",
    "gyro_timeout_s": "A gyro reading older than this (sim s) falls back to the wheels' yaw rate.",
    "max_input_gap_s": "A gap between inputs longer than this (s) is not integrated.",
    "late_tolerance_s": "An input up to this much (s) older than the last one handled is dropped "
                        "as late; older still means time went back (bag loop): the filter resets.",
    "wheel_joints": "Wheel joint names in the order front-left, front-right, back-left, back-right.",
    "wheel_radius": "Wheel radius (m), as in the URDF.",
    "wheel_track": "Distance between left and right wheels (m), as in the URDF.",
    "lidar_offset": "LiDAR position [x, y] in base_link (m).",
    "icr_offset": "Skid steer: the base turns about a point this far ahead of base_link (m), "
                  "so odometry adds a sideways slip of -icr_offset * yaw rate.",
    "map_wait_s": "Sim seconds the inputs wait for /semantic_map before dead reckoning starts.",
    "scan_height": "Height of the scan plane above the floor (m): which mapped objects it sees.",
    "motion_trans_per_m": "Std dev of travel per metre travelled (m/m).",
    "motion_trans_per_rad": "Std dev of travel per radian turned (m/rad).",
    "motion_lateral_per_m": "Std dev of sideways slip per metre travelled (m/m).",
    "motion_lateral_per_rad": "Std dev of sideways slip per radian turned (m/rad).",
    "motion_rot_per_rad": "Std dev of heading change per radian turned (rad/rad).",
    "motion_rot_per_m": "Std dev of heading change per metre travelled (rad/m).",
    "motion_trans_floor": "Std dev of travel per second, also at rest (m/s).",
    "motion_lateral_floor": "Std dev of sideways slip per second, also at rest (m/s).",
    "motion_rot_floor": "Std dev of heading change per second, also at rest (rad/s).",
    "motion_slip_per_m": "Std dev of travel and of sideways motion per metre of wheel slip (m/m); "
                         "slip: |wheel - gyro yaw rate| x wheel_track / 2, integrated.",
    "sigma_hit": "Std dev of a beam's range around the expected range (m).",
    "z_hit": "Mixture weight: beam hits the mapped surface.",
    "z_short": "Mixture weight: beam stopped short by something unmapped (moved cube, target).",
    "z_max": "Mixture weight: no return (reads +inf) where a surface was expected.",
    "z_rand": "Mixture weight: uniform random reading.",
    "lambda_short": "Rate of the exponential short-reading term (1/m).",
    "p_moved": "Probability that a mapped cube has been pushed away: its beams may also read "
               "what lies behind it.",
    "beam_exponent": "Exponent on the scan's summed log-likelihood, in (0, 1] (< 1 tempers "
                     "correlated beams).",
    "lockstep": "Take part in the sim bridge's lockstep barrier as node 'particle_filter'.",
    "lockstep_join_settle_s": "Wall s the inputs must stay matched before joining the lockstep.",
    "reliable_inputs": "Subscribe to sensors with reliable QoS (lockstep determinism needs every "
                       "message); false: sensor-data QoS (best effort, REP 2003).",
    "particles_every_n_scans": "Publish /localization/particles every n-th scan (0: never).",
    "particles_max": "At most this many particles (evenly picked) in /localization/particles: "
                     "each pose costs about 30 us to build and send.",
    "publish_transform": "Publish map -> base_link on /viz/transforms with each pose.",
    "warn_throttle_s": "Wall seconds between repeats of the same warning.",
}
NODE_NAME = "particle_filter"
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
MOTION_FIELDS = ("trans_per_m", "trans_per_rad", "lateral_per_m", "lateral_per_rad", "rot_per_rad",
                 "rot_per_m", "trans_floor", "lateral_floor", "rot_floor", "slip_per_m")


def config_from_parameters(p: dict) -> LocalizerConfig:
    motion = MotionNoise(**{name: p[f"motion_{name}"] for name in MOTION_FIELDS})
    beams = BeamModel(z_hit=p["z_hit"], z_short=p["z_short"], z_max=p["z_max"], z_rand=p["z_rand"],
                      sigma_hit=p["sigma_hit"], lambda_short=p["lambda_short"],
                      beam_exponent=p["beam_exponent"], p_moved=p["p_moved"])
    return LocalizerConfig(n_particles=int(p["n_particles"]), seed=int(p["seed"]),
                           initial_pose=tuple(p["initial_pose"]), initial_std=tuple(p["initial_std"]),
                           resample_ess_ratio=p["resample_ess_ratio"], regularization=p["regularization"],
                           min_update_ess_ratio=p["min_update_ess_ratio"], motion=motion, beams=beams,
                           use_gyro=p["use_gyro"], gyro_timeout_s=p["gyro_timeout_s"],
                           sensor_offset=tuple(p["lidar_offset"]), max_input_gap_s=p["max_input_gap_s"],
                           icr_offset=p["icr_offset"], late_tolerance_s=p["late_tolerance_s"],
                           wheel_track=p["wheel_track"])


class ParticleFilterNode(Node):
    def __init__(self) -> None:
        super().__init__("particle_filter")
        p = declare_parameters(self, "localization", "particle_filter.yaml", DESCRIPTIONS)
        self.p = p
        for name, size in (("initial_pose", 3), ("initial_std", 3), ("lidar_offset", 2), ("wheel_joints", 4)):
            if len(p[name]) != size:
                raise ValueError(f"parameter {name} needs {size} values, got {list(p[name])}")
        self.loc = Localizer(config_from_parameters(p))
        self._wheel_index: Optional[List[int]] = None
        self._wheel_names: List[bytes] = []
        self._scans = 0
        self._warnings = ThrottledWarnings(self, p["warn_throttle_s"])
        self._first_input_ns: Optional[int] = None

        # QoS events: publishers have no handlers, subscriptions only the incompatible-QoS
        # warning (each handler costs every executor wait)
        quiet, warn = quiet_publisher(), warn_incompatible_qos(self)
        self.pub_pose = self.create_publisher(PoseWithCovarianceStamped, "/localization/pose", RELIABLE,
                                              event_callbacks=quiet)
        self.pub_particles = self.create_publisher(PoseArray, "/localization/particles", RELIABLE,
                                                   event_callbacks=quiet)
        self.pub_tf = self.create_publisher(TransformStamped, "/viz/transforms", RELIABLE,
                                            event_callbacks=quiet)
        sensor_qos = RELIABLE if p["reliable_inputs"] else qos_profile_sensor_data

        def sub(msg_type, topic, callback, qos, raw=False):
            return self.create_subscription(msg_type, topic, callback, qos, event_callbacks=warn, raw=raw)

        sub(String, "/semantic_map", self._on_map, LATCHED)
        sub(PoseWithCovarianceStamped, "/initialpose", self._on_initial_pose, RELIABLE)
        # /imu and /joint_states are most of the traffic: taken raw, the few fields read
        # from the CDR bytes (localization.cdr)
        self._inputs = [sub(Imu, "/imu", self._on_imu, sensor_qos, raw=True),
                        sub(JointState, "/joint_states", self._on_joints, sensor_qos, raw=True),
                        sub(LaserScan, "/scan", self._on_scan, sensor_qos)]
        self.lockstep: Optional[LockstepParticipant] = None
        self._join_settle = SettledMatch(p["lockstep_join_settle_s"])
        self.get_logger().info(f"{p['n_particles']} particles around {list(p['initial_pose'])}; "
                               f"yaw rate from {'gyro' if p['use_gyro'] else 'wheels'}")

    # ------------------------------------------------------------------ lockstep
    @property
    def joining(self) -> bool:
        return bool(self.p["lockstep"]) and self.lockstep is None

    def try_join_lockstep(self) -> None:
        """Join only when every input is matched (and stays so): the bridge starts
        stepping once it sees our ack publisher, and no input may be missed. Called by
        the main loop (sim_bridge.node_support.spin_node) until it has joined."""
        counts = tuple(s.get_publisher_count() for s in self._inputs)
        if min(counts) == 0 or not self._join_settle.settled(counts):
            return
        self.lockstep = LockstepParticipant(self, self._process, name=NODE_NAME)
        self.get_logger().info("joined lockstep")

    # ------------------------------------------------------------------ inputs
    def _on_map(self, msg: String) -> None:
        try:
            world = WorldMap.from_semantic_map(json.loads(msg.data), scan_height=self.p["scan_height"])
        except (ValueError, TypeError) as exc:  # json.JSONDecodeError is a ValueError
            self._warnings.warn("map", f"semantic map ignored: {exc}")
            return
        self.loc.set_map(world)
        self.get_logger().info(f"semantic map: {len(world.boxes)} obstacles in the scan plane")

    def _on_initial_pose(self, msg: PoseWithCovarianceStamped) -> None:
        if msg.header.frame_id not in ("", "map"):
            self._warnings.warn("initialpose", f"/initialpose in frame '{msg.header.frame_id}' ignored: "
                                      "only 'map' is known")
            return
        q, pos = msg.pose.pose.orientation, msg.pose.pose.position
        mean = np.array([pos.x, pos.y, yaw_of_quaternion(q.x, q.y, q.z, q.w)])
        cov = pose_covariance_3x3(msg.pose.covariance)
        if not (np.isfinite(mean).all() and np.isfinite(cov).all()) or np.linalg.eigvalsh(cov).min() < 0:
            self._warnings.warn("initialpose", "/initialpose ignored: non-finite pose or covariance not "
                                      "positive semi-definite")
            return
        stamp = ns_of(msg.header.stamp)
        if stamp > 0:
            self.loc.add_initial_pose(stamp, mean, cov)  # applied in stamp order
        else:  # unstamped (typed on the command line): now
            self.loc.reset(mean, cov)
        self.get_logger().info(f"re-initialising at x={mean[0]:.3f} y={mean[1]:.3f} "
                               f"yaw={mean[2]:.3f} (std {np.sqrt(np.diag(cov)).round(3).tolist()})")

    def _on_imu(self, data: bytes) -> None:
        try:
            stamp, wz = imu_gyro_z(data)
        except CdrError as exc:
            self._warnings.warn("imu", f"/imu ignored: {exc}")
            return
        if not math.isfinite(wz):
            self._warnings.warn("imu", "/imu with a non-finite gyro z ignored")
            return
        self.loc.add_gyro(stamp, wz)

    def _on_joints(self, data: bytes) -> None:
        try:
            stamp, names, velocity = joint_state(data)
        except CdrError as exc:
            self._warnings.warn("joints", f"/joint_states ignored: {exc}")
            return
        if names != self._wheel_names:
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
        v, w = wheel_velocity(rates, self.p["wheel_radius"], self.p["wheel_track"])
        self.loc.add_wheels(stamp, v, w)

    def _on_scan(self, msg: LaserScan) -> None:
        problem = scan_layout_problem(msg)
        if problem:
            self._warnings.warn("scan", f"scan ignored: {problem}")
            return
        stamp = ns_of(msg.header.stamp)
        self.loc.add_scan(stamp, *scan_arrays(msg.ranges, msg.angle_min, msg.angle_increment,
                                              msg.range_min, msg.range_max))
        if not self.p["lockstep"]:
            self._process(stamp)

    # ------------------------------------------------------------------ outputs
    def _process(self, until_ns: int) -> None:
        if self.loc.world is None:
            # inputs wait (in order) for the map, so the first scans weigh against it
            # whatever order the map and the first sensors arrived in; only after
            # map_wait_s of sim time without one does the filter dead-reckon
            if self._first_input_ns is None:
                self._first_input_ns = until_ns
            if until_ns - self._first_input_ns < self.p["map_wait_s"] * 1e9:
                return
            self._warnings.warn("nomap", f"no /semantic_map after {self.p['map_wait_s']} s: dead reckoning only")
        for out in self.loc.process_until(until_ns):
            self._publish(out)
        for kind, text in self.loc.warnings:
            self._warnings.warn(kind, text)
        self.loc.warnings.clear()

    def _publish(self, out: PoseOutput) -> None:
        est = out.estimate
        stamp = time_of(out.stamp_ns)
        msg = PoseWithCovarianceStamped()
        msg.header.stamp, msg.header.frame_id = stamp, "map"
        _fill_pose(msg.pose.pose, est.mean)
        msg.pose.covariance = pose_covariance_6x6(est.cov)
        self.pub_pose.publish(msg)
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


def scan_layout_problem(msg: LaserScan) -> str:
    """Why a LaserScan's beam layout is unusable ('' when it is fine)."""
    n = len(msg.ranges)
    if n == 0:
        return "no ranges"
    if not all(math.isfinite(v) for v in (msg.angle_min, msg.angle_max, msg.angle_increment)):
        return "non-finite beam angles"
    if n > 1:
        if msg.angle_increment == 0.0:
            return "angle_increment is 0"
        expected = round((msg.angle_max - msg.angle_min) / msg.angle_increment) + 1
        if expected != n:
            return f"{n} ranges, but angle_min/max/increment give {expected} beams"
    return ""


def _fill_pose(pose: Pose, xyyaw) -> None:
    pose.position.x, pose.position.y = float(xyyaw[0]), float(xyyaw[1])
    pose.orientation.z, pose.orientation.w = math.sin(xyyaw[2] / 2.0), math.cos(xyyaw[2] / 2.0)


def main(args: Optional[List[str]] = None) -> None:
    spin_node(ParticleFilterNode, args)


if __name__ == "__main__":
    main()
