"""planner_node: drive the base to /navigate/goal along a planned path, on /cmd_vel.

A thin edge around :mod:`planner.core` (the goal's life is
:class:`~planner.core.navigator.Navigator`): messages become stamps (integer ns), poses
and arrays here and are queued; each control instant (``on_instant``) takes what its
stamp allows and the navigator computes the command, which is published stamped with the
instant. In lockstep (the default) the instants are the bridge's, the filter's poses are
read ``pose_delay_s`` late (after its acks), goals from ``goal_sources`` after theirs:
every output is a function of stamped inputs only. Without lockstep a 100 Hz timer on
the node's clock (sim time with use_sim_time) makes the instants.

Status JSON on /navigate/status: see the package README.
"""
from __future__ import annotations

import array
import json
import math
import time
from collections import deque
from typing import Deque, List, Optional, Set, Tuple

import numpy as np
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, TwistStamped
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
from navgrasp_common import qos
from navgrasp_common.core.lockstep import PendingInstants
from navgrasp_common.core.pose import DegenerateQuaternion, Pose2D, quaternion_of_yaw, yaw_of_quaternion
from navgrasp_common.core.semantic_map import SemanticMapError, parse_semantic_map
from navgrasp_common.lockstep import LockstepJoin, LockstepParticipant, parse_upstream
from navgrasp_common.node_support import (NavgraspNode, ThrottledWarnings, quiet_publisher, spin_node,
                                          warn_incompatible_qos)
from navgrasp_common.pose_msgs import PoseRejected, map_pose_2d
from navgrasp_common.sim_clock import take_over_sim_clock
from navgrasp_common.stamps import ns_of, time_of
from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Header, String

from .core.navigator import GOAL_NAN, UNKNOWN_FRAME, NavigatorConfig, Navigator, Status
from .parameters import NODE_NAME, PARAMS

POSE_HISTORY_NS = 2_000_000_000  # poses kept to place scans and predict
POSE_WAIT_POLL_S = 0.05  # wall s between re-checks of an instant waiting for its pose
MAP_FRAMES = ("map", "")
#: /navigate/status: the current status reaches a late subscriber
STATUS_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)


def status_json(status: Status, stamp_ns: int) -> str:
    """The /navigate/status text at instant ``stamp_ns`` (fields in the package README)."""
    goal = status.goal
    doc = {
        "stamp": stamp_ns,
        "state": status.state.value,
        "reason": status.reason,
        "message": status.message,
        "goal_stamp": status.goal_stamp_ns,
        "goal": None if goal is None or not goal.is_finite() else [round(goal.x, 4), round(goal.y, 4),
                                                                   round(goal.yaw, 4)],
        "distance": None if status.distance is None else round(status.distance, 4),
        "heading_error": None if status.heading_error is None else round(status.heading_error, 5),
        "replans": status.replans,
        "recoveries": status.recoveries,
        "retries": status.retries,
    }
    return json.dumps(doc, separators=(",", ":"))


class PlannerNode(NavgraspNode):
    def __init__(self) -> None:
        super().__init__(PARAMS)
        p = self.p
        self.nav = Navigator(PARAMS.config(p), NavigatorConfig(
            replan_period_s=p["replan_period_s"], replan_min_gain=p["replan_min_gain"],
            goal_timeout_s=p["goal_timeout_s"],
            pose_timeout_s=p["pose_timeout_s"], predict_pose=p["predict_pose"],
            actuation_latency_s=p["actuation_latency_s"]))
        self._warnings = ThrottledWarnings(self, p["warn_throttle_s"])
        self._walls = None  # the room's walls, once the semantic map came: poses outside are refused
        self._lockstep = bool(p["lockstep"])
        self._pose_delay_ns = int(round(p["pose_delay_s"] * 1e9)) if self._lockstep else 0
        sources = parse_upstream(list(p["goal_sources"]), p["pose_delay_s"]) if self._lockstep else {}
        self._goal_delay_ns = max(sources.values()) if sources else 0
        self._poses: Deque[Tuple[int, Pose2D]] = deque()
        self._scans: List[Tuple[int, np.ndarray, np.ndarray, float, float]] = []
        self._goals: List[Tuple[int, int, PoseStamped]] = []  # (stamp, arrival order, msg)
        self._goal_count = 0
        self._cancels: List[Tuple[int, int]] = []  # (stamp, arrival order) of /navigate/cancel
        self._last_status_key = None
        self._last_status_ns: Optional[int] = None
        self._last_costmap_ns: Optional[int] = None
        self._costmap_dirty = False
        self._last_ns = 0
        # lockstep instants, each handled once the pose it uses is in
        self._pending = PendingInstants(self._pose_in, self._handle_instant, p["pose_wait_s"], self._pose_late,
                                        time.monotonic)
        self._pose_period_ns = int(round(p["pose_period_s"] * 1e9))
        # one command per control period, at the first instant in it
        self._control_ns = int(round(p["control_period"] * 1e9))
        self._control_k: Optional[int] = None  # the period of the last command
        self._prev_instant = -1
        self._control_stamps: Set[int] = set()  # lockstep instants waiting that carry a command

        quiet, warn = quiet_publisher(), warn_incompatible_qos(self)
        self.pub_cmd = self.create_publisher(TwistStamped, "/cmd_vel", qos.COMMAND, event_callbacks=quiet)
        self.pub_status = self.create_publisher(String, "/navigate/status", STATUS_QOS, event_callbacks=quiet)
        self.pub_path = self.create_publisher(PathMsg, "/planner/path", qos.RELIABLE, event_callbacks=quiet)
        self.pub_costmap = self.create_publisher(OccupancyGrid, "/planner/costmap", qos.LATCHED,
                                                 event_callbacks=quiet)
        sensor_qos = qos.RELIABLE if p["reliable_inputs"] else qos.SENSOR_DATA

        def sub(msg_type, topic, callback, profile):
            return self.create_subscription(msg_type, topic, callback, profile, event_callbacks=warn)

        self._pose_sub = sub(PoseWithCovarianceStamped, "/localization/pose", self._on_pose, qos.RELIABLE)
        self._scan_sub = sub(LaserScan, "/scan", self._on_scan, sensor_qos)
        self._map_sub = sub(String, "/semantic_map", self._on_map, qos.LATCHED)
        inputs = [self._map_sub, self._pose_sub, self._scan_sub,
                  sub(PoseStamped, "/navigate/goal", self._on_goal, qos.RELIABLE),
                  sub(Header, "/navigate/cancel", self._on_cancel, qos.RELIABLE)]
        self._publish_status(force=True)
        if self._lockstep:
            upstream = {p["pose_source"]: self._pose_delay_ns, **sources}
            self.lockstep_join = LockstepJoin(
                self, lambda: LockstepParticipant(self, self._on_lockstep_instant, name=NODE_NAME, inputs=inputs,
                                                  upstream=upstream),
                inputs=[self._pose_sub, self._scan_sub, self._map_sub], settle_s=p["lockstep_join_settle_s"])
            # re-checks an instant waiting for its pose (wall time: sim time stands still then)
            self.create_timer(POSE_WAIT_POLL_S, self._drain, clock=Clock(clock_type=ClockType.STEADY_TIME))
        elif self.get_parameter("use_sim_time").value:
            # one command per /clock instant (the bridge's control steps), from the node's
            # own /clock reader: no timer to wake besides it
            feed = take_over_sim_clock(self)

            def on_clock(msg: ClockMsg) -> None:
                ns = ns_of(msg.clock)
                feed(ns)
                if ns > 0 and ns != self._last_ns and self._control_instant(ns):
                    self.on_instant(ns)

            self.create_subscription(ClockMsg, "/clock", on_clock, qos.CLOCK)
        else:
            self.create_timer(p["control_period"], self._on_timer)
        self.get_logger().info(f"planner: lockstep={self._lockstep}, pose delay {self._pose_delay_ns / 1e6:.0f} ms, "
                               f"goal sources {sorted(sources) or 'none'}")

    # ------------------------------------------------------------------ inputs
    def _on_map(self, msg: String) -> None:
        try:
            semantic_map = parse_semantic_map(msg.data)
        except SemanticMapError as exc:
            self._warnings.warn("map", f"semantic map ignored: {exc}")
            return
        self.nav.set_map(semantic_map)
        self._walls = semantic_map.room.walls
        self._costmap_dirty = True
        self.get_logger().info(f"semantic map: {len(semantic_map.obstacles)} cubes")

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        try:
            pose = map_pose_2d(msg.header, msg.pose.pose, self._walls)
        except PoseRejected as exc:
            self._warnings.warn("pose", f"/localization/pose ignored: {exc}")
            return
        stamp = ns_of(msg.header.stamp)
        if self._poses and stamp < self._poses[-1][0]:  # time went back (a reset): start over
            self._poses.clear()
        self._poses.append((stamp, pose))
        while self._poses and self._poses[0][0] < stamp - POSE_HISTORY_NS:
            self._poses.popleft()
        if self._pending:
            self._drain()

    def _on_scan(self, msg: LaserScan) -> None:
        if not self.p["use_live_layer"]:
            return
        n = len(msg.ranges)
        if n == 0 or not (math.isfinite(msg.angle_min) and math.isfinite(msg.angle_increment)):
            self._warnings.warn("scan", "scan without beams or with a non-finite angle layout ignored")
            return
        ranges = np.asarray(msg.ranges, dtype=float)
        angles = msg.angle_min + msg.angle_increment * np.arange(n)
        self._scans.append((ns_of(msg.header.stamp), ranges, angles, float(msg.range_max),
                            float(msg.range_min)))

    def _on_goal(self, msg: PoseStamped) -> None:
        self._goal_count += 1
        self._goals.append((ns_of(msg.header.stamp), self._goal_count, msg))

    def _on_cancel(self, msg: Header) -> None:
        self._goal_count += 1
        self._cancels.append((ns_of(msg.stamp), self._goal_count))

    # ------------------------------------------------------------------ the instant
    def _on_timer(self) -> None:
        """Realtime on the system clock: the instant is the clock's time."""
        now = self.get_clock().now().nanoseconds
        if now != self._last_ns:  # the timer's period is the control period
            self.on_instant(now)

    def _usable_pose(self, until_ns: int) -> Tuple[Optional[Pose2D], int]:
        """The latest pose stamped at or before ``until_ns`` (None, -1: none)."""
        for stamp, pose in reversed(self._poses):
            if stamp <= until_ns:
                return pose, stamp
        return None, -1

    # ------------------------------------------------------------------ lockstep: wait for the pose
    def _on_lockstep_instant(self, stamp_ns: int) -> int:
        """The lockstep's instant: handled once the pose it needs is in (the stamp it is done
        up to; less while it waits). The filter acks an instant after publishing its pose,
        but DDS orders samples per writer, not across a node's topics: a pose lost and
        repaired may arrive after the ack, and taking the older pose then would make two
        runs differ."""
        if self._control_instant(stamp_ns):
            self._control_stamps.add(stamp_ns)
        self._pending.add(stamp_ns)
        self._drain()
        if self._pending:  # waiting for a pose
            return self._pending.done_until
        # nothing it publishes is stamped in this control period any more: done through its end
        return (self._period_of(stamp_ns) + 1) * self._control_ns

    def _period_of(self, stamp_ns: int) -> int:
        """Control period k holds the stamps in (k, k + 1] x control_period (a replay's
        instant 0, before the run, is in a period of its own)."""
        return (stamp_ns - 1) // self._control_ns

    def _control_instant(self, stamp_ns: int) -> bool:
        """True for the first instant of a control period (and after time went back)."""
        k = self._period_of(stamp_ns)
        first = k != self._control_k or stamp_ns < self._prev_instant
        self._prev_instant = stamp_ns
        if first:
            self._control_k = k
        return first

    def _handle_instant(self, stamp_ns: int) -> None:
        if stamp_ns in self._control_stamps:
            self._control_stamps.discard(stamp_ns)
            self.on_instant(stamp_ns)

    def _needed_pose(self, stamp_ns: int) -> int:
        """Stamp of the filter's pose the instant uses: the last pose instant (a multiple of
        pose_period_s) at or before stamp_ns - pose_delay_s."""
        period = self._pose_period_ns
        return (stamp_ns - self._pose_delay_ns) // period * period

    def _pose_in(self, stamp_ns: int) -> bool:
        if stamp_ns not in self._control_stamps:
            return True  # no command: nothing to wait for
        need = self._needed_pose(stamp_ns)
        return need < self._pending.first or any(stamp == need for stamp, _ in reversed(self._poses))

    def _pose_late(self, stamp_ns: int) -> None:
        self._warnings.warn("pose_wait", f"no pose stamped {self._needed_pose(stamp_ns) / 1e9:.3f} s after "
                            f"{self.p['pose_wait_s']:g} s: instant {stamp_ns / 1e9:.3f} s goes on without it")

    def _drain(self) -> None:
        """Handle the waiting instants whose pose is in (or that waited pose_wait_s)."""
        if self._pending.drain() and self.lockstep_join is not None and self.lockstep_join.participant is not None:
            self.lockstep_join.participant.report_done(self._pending.done_until)

    def on_instant(self, stamp_ns: int) -> None:
        """Handle control instant ``stamp_ns``: inputs its stamp allows, one command."""
        if stamp_ns < self._last_ns:  # a world reset: forget the old world's inputs
            self._poses.clear()
            self._scans.clear()
        self._last_ns = stamp_ns
        pose, pose_ns = self._usable_pose(stamp_ns - self._pose_delay_ns)

        # scans, each placed with the pose at or just before its stamp, once that is usable
        if self._scans and pose is not None:
            keep = []
            for scan in sorted(self._scans, key=lambda s: s[0]):
                if scan[0] > pose_ns:
                    keep.append(scan)
                    continue
                at, _ = self._usable_pose(scan[0])
                if at is not None:
                    self.nav.scan(at, scan[1], scan[2], scan[3], scan[4])
            self._scans = keep

        # goals and cancels in stamp order (a stamp-0 cancel: at once), each source's delay late
        until = stamp_ns - self._goal_delay_ns
        due = sorted([(g[0], g[1], g[2]) for g in self._goals if g[0] <= until]
                     + [(c[0], c[1], None) for c in self._cancels if c[0] <= until or c[0] == 0],
                     key=lambda d: (d[0], d[1]))
        if due:
            self._goals = [g for g in self._goals if g[0] > until]
            self._cancels = [c for c in self._cancels if not (c[0] <= until or c[0] == 0)]
            for item_stamp, _, msg in due:  # the latest replaces the others
                if msg is None:
                    self.nav.cancel()
                    self.get_logger().info("goal canceled")
                else:
                    self._start_goal(msg, item_stamp, stamp_ns, pose)

        v, w = self.nav.step(stamp_ns, pose, pose_ns)
        cmd = TwistStamped()
        cmd.header.stamp, cmd.header.frame_id = time_of(stamp_ns), self.p["cmd_frame_id"]
        cmd.twist.linear.x, cmd.twist.angular.z = float(v), float(w)
        self.pub_cmd.publish(cmd)

        for key, text in self.nav.warnings:
            self._warnings.warn(key, text)
        self.nav.warnings.clear()
        if self.nav.new_path:
            self.nav.new_path = False
            self._publish_path(stamp_ns)
        self._publish_status(stamp_ns)
        self._maybe_publish_costmap(stamp_ns)

    def _start_goal(self, msg: PoseStamped, goal_stamp: int, now_ns: int, pose: Optional[Pose2D]) -> None:
        frame = msg.header.frame_id
        pos, q = msg.pose.position, msg.pose.orientation
        values = (pos.x, pos.y, q.x, q.y, q.z, q.w)
        if not all(math.isfinite(v) for v in values):
            self.nav.reject(GOAL_NAN, f"goal with a non-finite value {list(values)}", goal_stamp)
        elif frame not in MAP_FRAMES:
            self.nav.reject(UNKNOWN_FRAME, f"goal in frame '{frame}': only 'map' is known", goal_stamp)
        else:
            try:
                yaw = yaw_of_quaternion(q.x, q.y, q.z, q.w)
            except DegenerateQuaternion as exc:
                self.nav.reject(GOAL_NAN, f"goal orientation: {exc}", goal_stamp)
            else:
                self.nav.set_goal(Pose2D(float(pos.x), float(pos.y), yaw), goal_stamp, now_ns, pose)
        st = self.nav.status
        if st.reason:
            self.get_logger().warning(f"goal refused ({st.reason}): {st.message}")
        else:
            g = st.goal
            self.get_logger().info(f"goal ({g.x:.3f}, {g.y:.3f}, {math.degrees(g.yaw):.1f} deg): "
                                   f"path of {self.nav.path.length:.2f} m")

    # ------------------------------------------------------------------ outputs
    def _publish_status(self, stamp_ns: Optional[int] = None, force: bool = False) -> None:
        st = self.nav.status
        key = st.key()
        period_ns = self.p["status_period_s"] * 1e9
        due = (stamp_ns is not None and period_ns > 0
               and (self._last_status_ns is None or stamp_ns - self._last_status_ns >= period_ns))
        if force or key != self._last_status_key or due:
            if key != self._last_status_key and st.state.value in ("succeeded", "failed", "canceled"):
                self.get_logger().info(f"navigation {st.state.value}"
                                       f"{' (' + st.reason + ')' if st.reason else ''}")
            self._last_status_key = key
            if stamp_ns is not None:
                self._last_status_ns = stamp_ns
            self.pub_status.publish(String(data=status_json(st, self._last_ns if stamp_ns is None else stamp_ns)))

    def _publish_path(self, stamp_ns: int) -> None:
        path = self.nav.path
        msg = PathMsg()
        msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), "map"
        poses = []
        for x, y, yaw in np.asarray(path.poses) if path is not None else ():
            ps = PoseStamped()
            ps.header = msg.header
            ps.pose.position.x, ps.pose.position.y = float(x), float(y)
            _, _, ps.pose.orientation.z, ps.pose.orientation.w = quaternion_of_yaw(float(yaw))
            poses.append(ps)
        msg.poses = poses
        self.pub_path.publish(msg)

    def _maybe_publish_costmap(self, stamp_ns: int) -> None:
        costmap = self.nav.costmap
        if costmap is None:
            return
        period_ns = self.p["costmap_publish_period_s"] * 1e9
        due = period_ns > 0 and (self._last_costmap_ns is None or stamp_ns - self._last_costmap_ns >= period_ns)
        if not (due or self._costmap_dirty):
            return
        self._costmap_dirty = False
        self._last_costmap_ns = stamp_ns
        g = costmap.geometry
        msg = OccupancyGrid()
        msg.header.stamp, msg.header.frame_id = time_of(stamp_ns), "map"
        msg.info.map_load_time = msg.header.stamp
        msg.info.resolution = float(g.resolution)
        msg.info.width, msg.info.height = int(g.nx), int(g.ny)
        msg.info.origin.position.x = float(g.origin_x)
        msg.info.origin.position.y = float(g.origin_y)
        msg.info.origin.orientation.w = 1.0
        msg.data = array.array("b", costmap.occupancy_values().ravel().tobytes())
        self.pub_costmap.publish(msg)


def main(args: Optional[List[str]] = None) -> None:
    spin_node(PlannerNode, args, params=PARAMS)


if __name__ == "__main__":
    main()
