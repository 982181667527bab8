"""perception_node: the red target, the cubes and the table plane in the map frame.

A thin edge around :mod:`perception.core`: images become numpy arrays, the camera's
mounting comes from /robot_description (or parameters until it arrives), the robot's
pose from /localization/pose. :class:`~perception.core.sync.FrameSync` pairs colour,
depth and pose by stamp; each complete frame goes through
:func:`~perception.core.pipeline.process_frame` and is fused into the
:class:`~perception.core.tracking.SceneMap`. Publishes /perception/target_pose when the
target was seen in a frame, /perception/detections (markers of everything kept) after
every frame, and /perception/debug_image only while someone subscribes. In lockstep the
node handles each instant's frames before acking it (``sim_bridge.lockstep_participant``).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Dict, List, Optional

import numpy as np
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image
from sim_bridge.lockstep_participant import LockstepParticipant, SettledMatch, ns_of, time_of
from sim_bridge.node_support import ThrottledWarnings, quiet_publisher, spin_node, warn_incompatible_qos
from sim_bridge.params import declare_parameters
from std_msgs.msg import Header, String
from visualization_msgs.msg import Marker, MarkerArray

from .core.errors import InvalidInputError
from .core.geometry import CameraIntrinsics
from .core.mounting import fixed_chain_transform, planar_pose_matrix, transform_from_xyz_rpy
from .core.pipeline import PipelineParams, annotate, process_frame
from .core.plane import PlaneParams
from .core.segmentation import CUBE_COLOR_NAMES, TABLE_COLOR, TARGET_COLOR, HsvRange, SegmentationParams
from .core.sync import FrameSync, SyncParams
from .core.tracking import SceneMap, SceneMapParams, UpdateOutcome

COLORS = (TARGET_COLOR, *CUBE_COLOR_NAMES, TABLE_COLOR)
DESCRIPTIONS = {
    "base_frame": "The robot's base frame: /localization/pose gives map -> this frame.",
    "use_robot_description": "Take the camera mounting from /robot_description (fixed joints from "
                             "base_frame to the images' frame); until it arrives, and when false, "
                             "use camera_mount_xyz/rpy.",
    "camera_mount_xyz": "Optical frame position in base_frame [x, y, z] (m); as in the URDF.",
    "camera_mount_rpy": "Optical frame orientation in base_frame [roll, pitch, yaw] (rad, URDF "
                        "convention); as in the URDF (optical: z forward, x right, y down).",
    "min_depth_m": "Nearer depth is ignored (m).",
    "max_depth_m": "Farther depth is ignored (m).",
    "table_max_points": "Table pixels back-projected for the plane fit (random subset beyond).",
    "table_height_range_m": "A table plane outside [min, max] height is dropped (m).",
    "plane_iterations": "RANSAC hypotheses for the table plane.",
    "plane_inlier_threshold_m": "Point-to-plane distance counted as an inlier (m).",
    "plane_max_tilt_deg": "The table plane's normal must be within this of vertical (deg).",
    "seed": "Seed of the per-frame random generator (RANSAC, point subsets): a frame always "
            "gives the same answer.",
    "target_radius_m": "Known radius of the target cylinder (m).",
    "target_height_m": "Known height of the target cylinder (m).",
    "target_max_width_m": "Gate: a red blob's silhouette at most this wide (m).",
    "target_max_tall_m": "Gate: a red blob's silhouette at most this tall (m).",
    "target_min_on_table_ratio": "Gate: this fraction of a red blob's points must lie on the "
                                 "table plane's slab.",
    "cube_size_m": "Known edge length of the cubes (m).",
    "cube_min_pixels": "Gate: pixels a cube-coloured blob needs.",
    "cube_max_range_m": "Cubes farther than this from the camera (m) are not reported: depth noise "
                        "grows with range squared.",
    "cube_min_silhouette_iou": "Gate: the fitted cube drawn into the image must overlap its blob at "
                               "least this well (intersection over union, 0..1); a cube partly hidden "
                               "behind a nearer one does not.",
    "min_target_confidence": "Target detections below this confidence (0..1) are not fused.",
    "target_process_noise_m": "Target track: std dev of its random walk per update (m).",
    "cube_process_noise_m": "Cube tracks: std dev of the random walk per update (m).",
    "gate_chi2": "Mahalanobis^2 gate of the tracks (0: the 99 % chi-square quantile).",
    "reinit_after": "A track restarts after this many consistent detections outside its gate "
                    "(the object was moved).",
    "max_pose_gap_s": "A frame between two poses further apart than this (s) is dropped.",
    "max_pending_frames": "Frames waiting for their pose; older ones are dropped.",
    "late_tolerance_s": "An input this much (s) older than the newest means time went back "
                        "(bag loop): the node forgets its frames, poses and scene map.",
    "lockstep": "Take part in the sim bridge's lockstep barrier as node 'perception'.",
    "lockstep_join_settle_s": "Wall s the inputs must stay matched before joining the lockstep.",
    "reliable_inputs": "Subscribe to the images with reliable QoS (lockstep determinism needs "
                       "every frame); false: sensor-data QoS (best effort).",
    "marker_lifetime_s": "Lifetime of the detection markers (s; 0: until replaced).",
    "warn_throttle_s": "Wall seconds between repeats of the same warning.",
    **{f"hsv_{c}": f"HSV box of '{c}' [h_min, h_max, s_min, s_max, v_min, v_max] (OpenCV units: "
                   f"hue 0..179, h_min > h_max wraps through 0)." for c in COLORS},
}
NODE_NAME = "perception"
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
POSES = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
OPTICAL_FRAME = "rgbd_camera_optical_frame"
MOUNT_TOLERANCE = 2e-3  # parameters and URDF mounting agree within this (m, and rotation entries)
COLOR_RGBA = {"red": (0.9, 0.05, 0.05), "blue": (0.1, 0.2, 0.9), "pink": (1.0, 0.4, 0.7),
              "orange": (1.0, 0.5, 0.0), "yellow": (1.0, 0.9, 0.0), "black": (0.1, 0.1, 0.1),
              "brown": (0.55, 0.35, 0.2)}
TABLE_MARKER_SIDE_M = 0.8  # side of the square drawn for the table plane (m)
LABEL_HEIGHT_M = 0.08  # text size of the marker labels (m)


def pipeline_params(p: dict) -> PipelineParams:
    """The core's parameters from the node's."""
    classes = []
    for cls in SegmentationParams().classes:
        box = p.get(f"hsv_{cls.name}")
        classes.append(dataclasses.replace(cls, hsv=HsvRange(*map(int, box))) if box else cls)
    d = PipelineParams()
    return PipelineParams(
        segmentation=dataclasses.replace(d.segmentation, classes=tuple(classes)),
        plane=PlaneParams(iterations=int(p["plane_iterations"]),
                          inlier_threshold_m=p["plane_inlier_threshold_m"],
                          max_tilt_deg=p["plane_max_tilt_deg"], seed=int(p["seed"])),
        target=dataclasses.replace(d.target, radius_m=p["target_radius_m"], height_m=p["target_height_m"],
                                   max_width_m=p["target_max_width_m"], max_tall_m=p["target_max_tall_m"],
                                   min_on_table_ratio=p["target_min_on_table_ratio"]),
        cube=dataclasses.replace(d.cube, size_m=p["cube_size_m"], min_pixels=int(p["cube_min_pixels"]),
                                 max_range_m=p["cube_max_range_m"],
                                 min_silhouette_iou=p["cube_min_silhouette_iou"]),
        min_depth_m=p["min_depth_m"], max_depth_m=p["max_depth_m"],
        table_max_points=int(p["table_max_points"]),
        table_height_range_m=tuple(p["table_height_range_m"]))


def scene_params(p: dict) -> SceneMapParams:
    gate = p["gate_chi2"] if p["gate_chi2"] > 0 else None
    d = SceneMapParams()
    return SceneMapParams(
        target=dataclasses.replace(d.target, process_noise_m=p["target_process_noise_m"], gate_chi2=gate,
                                   reinit_after=int(p["reinit_after"])),
        cube=dataclasses.replace(d.cube, process_noise_m=p["cube_process_noise_m"], gate_chi2=gate,
                                 reinit_after=int(p["reinit_after"])),
        min_target_confidence=p["min_target_confidence"])


def rgb_of(msg: Image) -> np.ndarray:
    """sensor_msgs/Image rgb8 or bgr8 -> (H, W, 3) uint8 rgb; raises InvalidInputError."""
    if msg.encoding not in ("rgb8", "bgr8"):
        raise InvalidInputError(f"colour image encoding '{msg.encoding}' (need rgb8 or bgr8)")
    rows = _rows(msg, 3)
    img = rows[:, :3 * msg.width].reshape(msg.height, msg.width, 3)
    return np.ascontiguousarray(img[:, :, ::-1] if msg.encoding == "bgr8" else img)


def depth_of(msg: Image) -> np.ndarray:
    """sensor_msgs/Image 32FC1 (m) or 16UC1 (mm, REP 118) -> (H, W) float32 m."""
    if msg.encoding == "32FC1":
        dtype, scale = np.dtype(">f4" if msg.is_bigendian else "<f4"), 1.0
    elif msg.encoding in ("16UC1", "mono16"):
        dtype, scale = np.dtype(">u2" if msg.is_bigendian else "<u2"), 1e-3
    else:
        raise InvalidInputError(f"depth image encoding '{msg.encoding}' (need 32FC1 or 16UC1)")
    rows = _rows(msg, dtype.itemsize)
    d = rows[:, :dtype.itemsize * msg.width].copy().view(dtype).reshape(msg.height, msg.width)
    out = d.astype(np.float32)
    if scale != 1.0:
        out[d == 0] = np.nan  # 0 mm: no reading
        out *= scale
    return out


def _rows(msg: Image, bytes_per_pixel: int) -> np.ndarray:
    if msg.width == 0 or msg.height == 0:
        raise InvalidInputError(f"image of size {msg.width}x{msg.height}")
    if msg.step < bytes_per_pixel * msg.width or len(msg.data) < msg.step * msg.height:
        raise InvalidInputError(f"{msg.encoding} image {msg.width}x{msg.height} with step "
                                f"{msg.step} and {len(msg.data)} bytes of data")
    return np.frombuffer(msg.data, dtype=np.uint8, count=msg.step * msg.height).reshape(msg.height, msg.step)


class PerceptionNode(Node):
    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        p = declare_parameters(self, "perception", "perception.yaml", DESCRIPTIONS)
        self.p = p
        for name, size in (("camera_mount_xyz", 3), ("camera_mount_rpy", 3), ("table_height_range_m", 2),
                           *((f"hsv_{c}", 6) for c in COLORS)):
            if len(p[name]) != size:
                raise ValueError(f"parameter {name} needs {size} values, got {list(p[name])}")
        self.params = pipeline_params(p)
        self.scene = SceneMap(scene_params(p))
        self.sync = FrameSync(SyncParams(max_pose_gap_s=p["max_pose_gap_s"],
                                         max_pending_frames=int(p["max_pending_frames"]),
                                         late_tolerance_s=p["late_tolerance_s"]))
        self._param_mount = {OPTICAL_FRAME: transform_from_xyz_rpy(p["camera_mount_xyz"],
                                                                   p["camera_mount_rpy"])}
        self._urdf: Optional[str] = None
        self._urdf_mount: Dict[str, Optional[np.ndarray]] = {}  # frame -> T (None: not in the URDF)
        self._intrinsics: Optional[CameraIntrinsics] = None  # the last camera_info's, for the log
        self._warnings = ThrottledWarnings(self, p["warn_throttle_s"])

        quiet, warn = quiet_publisher(), warn_incompatible_qos(self)
        self.pub_target = self.create_publisher(PoseStamped, "/perception/target_pose", RELIABLE,
                                                event_callbacks=quiet)
        self.pub_markers = self.create_publisher(MarkerArray, "/perception/detections", RELIABLE,
                                                 event_callbacks=quiet)
        self.pub_debug = self.create_publisher(Image, "/perception/debug_image", RELIABLE,
                                               event_callbacks=quiet)
        images = RELIABLE if p["reliable_inputs"] else qos_profile_sensor_data

        def sub(msg_type, topic, callback, qos):
            return self.create_subscription(msg_type, topic, callback, qos, event_callbacks=warn)

        sub(String, "/robot_description", self._on_description, LATCHED)
        self._inputs = [sub(Image, "/camera/color/image_raw", self._on_color, images),
                        sub(Image, "/camera/depth/image_raw", self._on_depth, images),
                        sub(CameraInfo, "/camera/color/camera_info", self._on_info, RELIABLE),
                        sub(PoseWithCovarianceStamped, "/localization/pose", self._on_pose, POSES)]
        self.lockstep: Optional[LockstepParticipant] = None
        self._join_settle = SettledMatch(p["lockstep_join_settle_s"])
        self.get_logger().info("waiting for camera images, camera_info and /localization/pose")

    # ------------------------------------------------------------------ lockstep
    @property
    def joining(self) -> bool:
        return bool(self.p["lockstep"]) and self.lockstep is None

    def try_join_lockstep(self) -> None:
        """Join once the images, camera_info and /localization/pose are matched (and stay
        so): the bridge steps as soon as every participant acks, and a pose published
        before its publisher was matched is lost for good (measured: on a loaded machine
        the mission's first 17 of 40 frames were dropped, waiting for poses that never
        came, when perception joined before the particle filter's publisher matched)."""
        counts = tuple(s.get_publisher_count() for s in self._inputs)
        if min(counts) == 0 or not self._join_settle.settled(counts):
            return
        self.lockstep = LockstepParticipant(self, lambda _ns: self._process(), name=NODE_NAME)
        self.get_logger().info("joined lockstep")

    # ------------------------------------------------------------------ inputs
    def _on_description(self, msg: String) -> None:
        if not self.p["use_robot_description"]:
            return
        self._urdf, self._urdf_mount = msg.data, {}
        self._mounting(OPTICAL_FRAME)  # checked now: a bad URDF is reported at once

    def _mounting(self, frame_id: str) -> Optional[np.ndarray]:
        """T_base_optical of the images' frame: from the URDF when there is one, else
        from the parameters (which describe OPTICAL_FRAME)."""
        if self._urdf is not None and frame_id not in self._urdf_mount:
            try:
                T = fixed_chain_transform(self._urdf, self.p["base_frame"], frame_id)
            except InvalidInputError as exc:
                T = None
                self.get_logger().warning(f"camera mounting not taken from /robot_description: {exc}")
            self._urdf_mount[frame_id] = T
            ref = self._param_mount.get(frame_id)
            if T is not None and ref is not None and (np.abs(ref - T).max() > MOUNT_TOLERANCE):
                self.get_logger().warning(f"camera_mount_xyz/rpy differ from /robot_description's "
                                          f"{self.p['base_frame']} -> {frame_id}; using the URDF")
            if T is not None:
                self.get_logger().info(f"camera mounting from /robot_description: {frame_id} at "
                                       f"{np.round(T[:3, 3], 3).tolist()} m in {self.p['base_frame']}")
        T = self._urdf_mount.get(frame_id)
        if T is None:
            T = self._param_mount.get(frame_id)
        if T is None:
            self._warnings.warn("mount", f"images in frame '{frame_id}': no mounting known for it "
                                f"(the parameters describe '{OPTICAL_FRAME}')")
        return T

    def _on_info(self, msg: CameraInfo) -> None:
        try:
            intr = CameraIntrinsics.from_k(msg.k, msg.width, msg.height)
        except InvalidInputError as exc:
            self._warnings.warn("info", f"camera_info ignored: {exc}")
            return
        if intr != self._intrinsics:
            self.get_logger().info(f"camera {intr.width}x{intr.height}, fx {intr.fx:.1f} "
                                   f"fy {intr.fy:.1f} cx {intr.cx:.1f} cy {intr.cy:.1f}")
            self._intrinsics = intr
        self.sync.add_info(ns_of(msg.header.stamp), intr)
        self._after_input()

    def _on_color(self, msg: Image) -> None:
        try:
            self.sync.add_color(ns_of(msg.header.stamp), (rgb_of(msg), msg.header.frame_id))
        except InvalidInputError as exc:
            self._warnings.warn("color", f"colour image ignored: {exc}")
            return
        self._after_input()

    def _on_depth(self, msg: Image) -> None:
        try:
            self.sync.add_depth(ns_of(msg.header.stamp), depth_of(msg))
        except InvalidInputError as exc:
            self._warnings.warn("depth", f"depth image ignored: {exc}")
            return
        self._after_input()

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        if msg.header.frame_id not in ("", "map"):
            self._warnings.warn("pose", f"/localization/pose in frame '{msg.header.frame_id}' ignored: need 'map'")
            return
        q, pos = msg.pose.pose.orientation, msg.pose.pose.position
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        if not all(math.isfinite(v) for v in (pos.x, pos.y, yaw)):
            self._warnings.warn("pose", "/localization/pose with non-finite values ignored")
            return
        self.sync.add_pose(ns_of(msg.header.stamp), pos.x, pos.y, yaw)
        self._after_input()

    def _after_input(self) -> None:
        if self.sync.resets:
            self.sync.resets = 0
            self.scene = SceneMap(self.scene.params)
            self._warnings.warn("reset", "time went back (bag loop?): frames, poses and scene map forgotten")
        if not self.p["lockstep"]:
            self._process()

    # ------------------------------------------------------------------ processing
    def _process(self) -> None:
        for frame in self.sync.ready():
            self._handle(frame)
        for stamp, why in self.sync.dropped:
            self._warnings.warn("drop", f"frame at {stamp * 1e-9:.3f} s dropped: {why}")
        self.sync.dropped.clear()

    def _handle(self, frame) -> None:
        rgb, frame_id = frame.color
        T_base_opt = self._mounting(frame_id or OPTICAL_FRAME)
        if T_base_opt is None:
            return
        T = planar_pose_matrix(*frame.pose) @ T_base_opt
        try:
            result = process_frame(rgb, frame.depth, frame.info, T, self.params)
        except InvalidInputError as exc:
            self._warnings.warn("frame", f"frame at {frame.stamp_ns * 1e-9:.3f} s skipped: {exc}")
            return
        if result.reason:
            self._warnings.warn("frame", f"frame at {frame.stamp_ns * 1e-9:.3f} s: {result.reason}")
        outcomes = self.scene.update(result)
        stamp = time_of(frame.stamp_ns)
        target_outcome = outcomes.get("target")
        if target_outcome is not None and target_outcome is not UpdateOutcome.REJECTED:
            msg = PoseStamped()
            msg.header.stamp, msg.header.frame_id = stamp, "map"
            x, y, z = self.scene.target.position
            msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = float(x), float(y), float(z)
            msg.pose.orientation.w = 1.0
            self.pub_target.publish(msg)
            if target_outcome is not UpdateOutcome.ACCEPTED:
                self.get_logger().info(f"target {target_outcome.value} at "
                                       f"({x:.3f}, {y:.3f}, {z:.3f}) m")
        self.pub_markers.publish(self._markers(stamp))
        self.get_logger().debug(f"frame at {frame.stamp_ns * 1e-9:.3f} s handled")
        if self.pub_debug.get_subscription_count() > 0:
            img = annotate(rgb, result)
            self.pub_debug.publish(Image(header=Header(stamp=stamp, frame_id=frame_id), height=img.shape[0],
                                         width=img.shape[1], encoding="rgb8", is_bigendian=0,
                                         step=3 * img.shape[1], data=img.tobytes()))

    def _markers(self, stamp) -> MarkerArray:
        """Markers of what the scene map holds: target, cubes (with colour labels), table."""
        out: List[Marker] = []
        lifetime = self.p["marker_lifetime_s"]

        def marker(ns: str, mid: int, kind: int, xyz, scale, rgb, yaw: float = 0.0, text: str = ""):
            m = Marker(ns=ns, id=mid, type=kind, action=Marker.ADD, text=text)
            m.header.stamp, m.header.frame_id = stamp, "map"
            m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in xyz)
            m.pose.orientation.z, m.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
            m.scale.x, m.scale.y, m.scale.z = (float(v) for v in scale)
            m.color.r, m.color.g, m.color.b, m.color.a = (*rgb, 1.0)
            m.lifetime.sec, m.lifetime.nanosec = int(lifetime), int((lifetime % 1) * 1e9)
            out.append(m)

        tp = self.params.target
        if self.scene.target is not None:
            pos = self.scene.target.position
            marker("target", 0, Marker.CYLINDER, pos, (2 * tp.radius_m, 2 * tp.radius_m, tp.height_m),
                   COLOR_RGBA["red"])
            marker("labels", 0, Marker.TEXT_VIEW_FACING, pos + (0, 0, tp.height_m), (0, 0, LABEL_HEIGHT_M),
                   (1.0, 1.0, 1.0), text="target")
        size = self.params.cube.size_m
        for i, color in enumerate(CUBE_COLOR_NAMES):
            ct = self.scene.cubes.get(color)
            if ct is None:
                continue
            x, y = ct.track.position
            marker("cubes", i, Marker.CUBE, (x, y, self.params.cube.floor_z_m + size / 2),
                   (size, size, size), COLOR_RGBA[color], yaw=ct.yaw)
            marker("labels", 1 + i, Marker.TEXT_VIEW_FACING, (x, y, size + LABEL_HEIGHT_M),
                   (0, 0, LABEL_HEIGHT_M), (1.0, 1.0, 1.0), text=color)
        if self.scene.table is not None:
            c = self.scene.table.centroid
            marker("table", 0, Marker.CUBE, (c[0], c[1], self.scene.table.height_at(c[0], c[1])),
                   (TABLE_MARKER_SIDE_M, TABLE_MARKER_SIDE_M, 0.005), COLOR_RGBA["brown"])
        return MarkerArray(markers=out)


def main(args: Optional[List[str]] = None) -> None:
    spin_node(PerceptionNode, args)


if __name__ == "__main__":
    main()
