"""perception_node: the red target, the cubes and the table plane in the map frame.

A thin edge around :mod:`perception.core`: images become numpy arrays, the camera's
mounting comes from /robot_description (or parameters until it arrives), the robot's
pose from /localization/pose. :class:`~perception.core.sync.FrameSync` pairs colour,
depth and pose by stamp; each complete frame goes through
:func:`~perception.core.pipeline.process_frame` and is fused into the
:class:`~perception.core.tracking.SceneMap`. Publishes /perception/target_pose when the
target was seen in a frame, /perception/detections (markers of everything kept) after
every frame, and /perception/debug_image only while someone subscribes. In lockstep the
node handles each instant's frames before acking it (``navgrasp_common.lockstep``).
"""
from __future__ import annotations

import math
from typing import Dict, List, Optional

import numpy as np
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from navgrasp_common import qos
from navgrasp_common.clock_guard import ClockGuard
from navgrasp_common.core.pose import planar_pose_matrix
from navgrasp_common.lockstep import LockstepJoin, LockstepParticipant
from navgrasp_common.node_support import (NavgraspNode, ThrottledWarnings, quiet_publisher, spin_node,
                                          warn_incompatible_qos)
from navgrasp_common.pose_msgs import PoseRejected, map_pose_2d
from navgrasp_common.stamps import ns_of, time_of
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Header, String
from visualization_msgs.msg import Marker, MarkerArray

from .convert import depth_of, rgb_of
from .core.errors import InvalidInputError
from .core.geometry import CameraIntrinsics
from .core.mounting import fixed_chain_transform, transform_from_xyz_rpy
from .core.pipeline import annotate, process_frame
from .core.segmentation import CUBE_COLOR_NAMES
from .core.sync import FrameSync
from .core.tracking import SceneMap, UpdateOutcome
from .parameters import NODE_NAME, PARAMS

OPTICAL_FRAME = "rgbd_camera_optical_frame"
MOUNT_TOLERANCE = 2e-3  # parameters and URDF mounting agree within this (m, and rotation entries)
COLOR_RGBA = {"red": (0.9, 0.05, 0.05), "blue": (0.1, 0.2, 0.9), "pink": (1.0, 0.4, 0.7),
              "orange": (1.0, 0.5, 0.0), "yellow": (1.0, 0.9, 0.0), "black": (0.1, 0.1, 0.1),
              "brown": (0.55, 0.35, 0.2)}
TABLE_MARKER_SIDE_M = 0.8  # side of the square drawn for the table plane (m)
LABEL_HEIGHT_M = 0.08  # text size of the marker labels (m)


class PerceptionNode(NavgraspNode):
    def __init__(self) -> None:
        super().__init__(PARAMS)
        p = self.p
        for name, size in (("camera_mount_xyz", 3), ("camera_mount_rpy", 3), ("table_height_range_m", 2)):
            if len(p[name]) != size:
                raise ValueError(f"parameter {name} needs {size} values, got {list(p[name])}")
        cfg = PARAMS.config(p)
        self.params = cfg.pipeline
        self.scene = SceneMap(cfg.scene)
        self.sync = FrameSync(cfg.sync)
        self._param_mount = {OPTICAL_FRAME: transform_from_xyz_rpy(p["camera_mount_xyz"],
                                                                   p["camera_mount_rpy"])}
        self._urdf: Optional[str] = None
        self._urdf_mount: Dict[str, Optional[np.ndarray]] = {}  # frame -> T (None: not in the URDF)
        self._intrinsics: Optional[CameraIntrinsics] = None  # the last camera_info's, for the log
        self._warnings = ThrottledWarnings(self, p["warn_throttle_s"])
        self._clock = ClockGuard(self, p["max_stamp_offset_s"], on_back=self._on_clock_back,
                                 warn=self._warnings.warn, on_first=self._on_first_clock)

        quiet, warn = quiet_publisher(), warn_incompatible_qos(self)
        self.pub_target = self.create_publisher(PoseStamped, "/perception/target_pose", qos.RELIABLE,
                                                event_callbacks=quiet)
        self.pub_markers = self.create_publisher(MarkerArray, "/perception/detections", qos.RELIABLE,
                                                 event_callbacks=quiet)
        self.pub_debug = self.create_publisher(Image, "/perception/debug_image", qos.IMAGES,
                                               event_callbacks=quiet)
        images = qos.IMAGES if p["reliable_inputs"] else qos.SENSOR_DATA

        def sub(msg_type, topic, callback, qos):
            return self.create_subscription(msg_type, topic, callback, qos, event_callbacks=warn)

        description = sub(String, "/robot_description", self._on_description, qos.LATCHED)
        self._inputs = [sub(Image, "/camera/color/image_raw", self._on_color, images),
                        sub(Image, "/camera/depth/image_raw", self._on_depth, images),
                        sub(CameraInfo, "/camera/color/camera_info", self._on_info, qos.SENSOR),
                        sub(PoseWithCovarianceStamped, "/localization/pose", self._on_pose, qos.RELIABLE)]
        if p["lockstep"]:
            # join once the images, camera_info and /localization/pose are matched (and stay
            # so): a pose published before its publisher was matched is lost for good, and
            # the frames waiting for it with it
            self.lockstep_join = LockstepJoin(
                self, lambda: self._clock.forward_to(LockstepParticipant(
                    self, self._on_instant, name=NODE_NAME, inputs=[description, *self._inputs],
                    subscribe_clock=False)),
                inputs=self._inputs, settle_s=p["lockstep_join_settle_s"])
        self.get_logger().info("waiting for camera images, camera_info and /localization/pose")

    # ------------------------------------------------------------------ inputs
    def _on_first_clock(self) -> None:
        self.sync.resets_on_stamps = False  # from now on only /clock going back resets

    def _on_clock_back(self) -> None:
        self.sync.reset()
        self.scene = SceneMap(self.scene.params)
        self._warnings.warn("reset", f"/clock went back to {self._clock.now_ns / 1e9:.3f} s (bag loop?): "
                                     "frames, poses and scene map forgotten")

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
        if not self._clock.accepts(ns_of(msg.header.stamp), "camera_info"):
            return
        self.sync.add_info(ns_of(msg.header.stamp), intr)
        self._after_input()

    def _on_color(self, msg: Image) -> None:
        if not self._clock.accepts(ns_of(msg.header.stamp), "colour image"):
            return
        try:
            self.sync.add_color(ns_of(msg.header.stamp), (rgb_of(msg), msg.header.frame_id))
        except InvalidInputError as exc:
            self._warnings.warn("color", f"colour image ignored: {exc}")
            return
        self._after_input()

    def _on_depth(self, msg: Image) -> None:
        if not self._clock.accepts(ns_of(msg.header.stamp), "depth image"):
            return
        try:
            self.sync.add_depth(ns_of(msg.header.stamp), depth_of(msg))
        except InvalidInputError as exc:
            self._warnings.warn("depth", f"depth image ignored: {exc}")
            return
        self._after_input()

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        try:
            pose = map_pose_2d(msg.header, msg.pose.pose)
        except PoseRejected as exc:
            self._warnings.warn("pose", f"/localization/pose ignored: {exc}")
            return
        if not self._clock.accepts(ns_of(msg.header.stamp), "/localization/pose"):
            return
        self.sync.add_pose(ns_of(msg.header.stamp), pose.x, pose.y, pose.yaw)
        self._after_input()
        join = self.lockstep_join
        if join is not None and join.joined and self.sync.oldest_pending() is not None:
            # a frame may have waited for this pose: handle it now, not at the next instant
            # (the bridge may be waiting for our ack)
            self._process()
            join.participant.report_done(self._done_until(join.participant.gate.last_handled))

    def _after_input(self) -> None:
        if self.sync.resets:
            self.sync.resets = 0
            self.scene = SceneMap(self.scene.params)
            self._warnings.warn("reset", "time went back (bag loop?): frames, poses and scene map forgotten")
        if not self.p["lockstep"]:
            self._process()

    # ------------------------------------------------------------------ processing
    def _on_instant(self, stamp_ns: int) -> int:
        """Lockstep: handle every complete frame whose pose is known; done up to the instant,
        or just before the oldest frame still waiting (for its pose)."""
        self._process()
        return self._done_until(stamp_ns)

    def _done_until(self, stamp_ns: int) -> int:
        waiting = self.sync.oldest_pending()
        return stamp_ns if waiting is None else min(stamp_ns, waiting - 1)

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
    spin_node(PerceptionNode, args, params=PARAMS)


if __name__ == "__main__":
    main()
