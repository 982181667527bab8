"""A small lockstep participant that watches the graph's topics and prints a summary.

Used by scripts/run_mission.sh (``ros2 run navgrasp_eval observer``); evaluation only: it
may read ground truth. It counts what each topic carries (rate in sim time, frame),
scores the localization and target estimates against ground truth, prints progress every
few sim seconds and a one-line summary at the end, and writes the figures as JSON.

It costs the graph little: every topic is taken as raw CDR bytes (never built into a
Python message): the counted ones only have the frame id read from the header at the
front, the scored ones the stamp and position (``navgrasp_common.cdr``), /clock its
stamp; the camera's frames are counted by their camera_info (one per frame, same stamp)
instead of the 300 kB images, the 50-100 Hz streams (/imu, /joint_states,
/gripper/touch) are not watched at all (the recorder has them), and it acks ahead
(nobody reads what it publishes).
"""
from __future__ import annotations

import argparse
import json
import math
import time
from collections import defaultdict
from typing import Dict, List, Optional

import rclpy
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from navgrasp_common import qos
from navgrasp_common.cdr import CdrError, clock_ns, header_frame_id, stamped_position
from navgrasp_common.lockstep import LockstepParticipant
from navgrasp_common.node_support import run_node
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, LaserScan
from visualization_msgs.msg import MarkerArray

COUNTED = {"/camera/color/camera_info": CameraInfo, "/scan": LaserScan,
           "/perception/detections": MarkerArray}  # counted from raw bytes
SCORED = {"/ground_truth/odom": Odometry, "/ground_truth/target_pose": PoseStamped,
          "/localization/pose": PoseWithCovarianceStamped, "/perception/target_pose": PoseStamped}
WATCHED = {**COUNTED, **SCORED}
HEADER_FIRST = set(WATCHED) - {"/perception/detections"}
GT_KEEP = 200  # ground-truth poses kept by stamp, to score the latest estimate
PROGRESS_EVERY_S = 5.0
ACK_LEAD_S = 0.3  # sim s the leader may run ahead of the observer
END_WAIT_S = 30.0  # wall s to wait at the end for the bridge to finish (every node done)
IN_FLIGHT_S = 0.3  # wall s after the bridge is gone for the last messages in flight


class Observer(Node):
    def __init__(self, duration: float) -> None:
        super().__init__("observer")
        self.duration = duration
        self.counts: Dict[str, int] = defaultdict(int)
        self.frames: Dict[str, str] = {}
        self.odom: Optional[tuple] = None  # the latest true position (x, y, z)
        self.first_odom: Optional[tuple] = None
        self.truth: Dict[int, tuple] = {}
        self.loc_error: Optional[float] = None
        self.loc_error_max = 0.0
        self.target_truth: Optional[tuple] = None  # the cylinder's true position
        self.target_error: Optional[float] = None
        self.last_s = 0.0
        self.next_progress = PROGRESS_EVERY_S
        for topic, msg_type in COUNTED.items():
            self.create_subscription(msg_type, topic, lambda data, t=topic: self._count_raw(t, data),
                                     qos.RELIABLE, raw=True)
        for topic, msg_type in SCORED.items():
            self.create_subscription(msg_type, topic, lambda data, t=topic: self._score(t, data),
                                     qos.RELIABLE, raw=True)
        self.create_subscription(Clock, "/clock", self._on_clock, qos.CLOCK, raw=True)
        self.lockstep = LockstepParticipant(self, subscribe_clock=False, ack_ahead_ns=int(ACK_LEAD_S * 1e9))

    def _count_raw(self, topic: str, data: bytes) -> None:
        self.counts[topic] += 1
        if topic in HEADER_FIRST and topic not in self.frames:
            try:
                self.frames[topic] = header_frame_id(data)
            except CdrError:  # not a message with a header: its frame stays unknown
                pass

    def _score(self, topic: str, data: bytes) -> None:
        try:
            stamp, frame, pos = stamped_position(data, child_frame=topic == "/ground_truth/odom")
        except CdrError:
            self.get_logger().warning(f"{topic}: a message that is not a {SCORED[topic].__name__} ignored")
            return
        self.counts[topic] += 1
        self.frames[topic] = frame
        if topic == "/ground_truth/odom":
            self.odom = pos
            self.first_odom = self.first_odom or pos
            self.truth[stamp] = pos[:2]
            if len(self.truth) > GT_KEEP:
                del self.truth[min(self.truth)]
        elif topic == "/localization/pose":  # evaluation: the estimate against the truth
            if stamp in self.truth:
                x, y = self.truth[stamp]
                self.loc_error = math.hypot(pos[0] - x, pos[1] - y)
                self.loc_error_max = max(self.loc_error_max, self.loc_error)
        elif topic == "/ground_truth/target_pose":
            self.target_truth = pos
        elif topic == "/perception/target_pose" and self.target_truth is not None:
            self.target_error = math.dist(pos, self.target_truth)

    def _on_clock(self, data: bytes) -> None:
        try:
            ns = clock_ns(data)
        except CdrError:
            return
        self.lockstep.on_clock(ns)
        self.last_s = max(self.last_s, ns / 1e9)
        if self.last_s >= self.next_progress:
            self.next_progress += PROGRESS_EVERY_S
            self.get_logger().info(f"t={self.last_s:.1f}/{self.duration:.0f} s sim, "
                                   f"{sum(self.counts.values())} messages")

    @property
    def done(self) -> bool:
        return self.last_s >= self.duration - 1e-9

    def summary(self) -> dict:
        rows = {t: {"messages": self.counts[t],
                    "rate_hz": round(self.counts[t] / self.last_s, 2) if self.last_s else 0.0,
                    "frame_id": self.frames.get(t, "")} for t in WATCHED}
        moved = 0.0
        if self.odom and self.first_odom:
            moved = math.hypot(self.odom[0] - self.first_odom[0], self.odom[1] - self.first_odom[1])
        return {"sim_time_s": self.last_s, "topics": rows, "robot_moved_m": moved,
                "localization_error_m": self.loc_error, "localization_error_max_m": self.loc_error_max,
                "target_error_m": self.target_error}


def main(args: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, required=True, help="sim seconds to watch")
    parser.add_argument("--summary", help="write the figures as JSON here")
    opts, ros_args = parser.parse_known_args(args)
    run_node(lambda: Observer(opts.duration), lambda node: _watch(node, opts.summary), ros_args)


def _watch(node: Observer, summary_path: Optional[str]) -> None:
    executor = EventsExecutor()
    executor.add_node(node)
    while rclpy.ok() and not node.done:
        executor.spin_once(timeout_sec=0.1)
    # the followers may still be finishing the last instants: the bridge exits once
    # every participant is done with the last one, then what they sent is in flight
    deadline = time.monotonic() + END_WAIT_S
    while rclpy.ok() and node.count_publishers("/clock") and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    end = time.monotonic() + IN_FLIGHT_S
    while rclpy.ok() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    s = node.summary()
    for topic, row in s["topics"].items():
        node.get_logger().info(f"{topic:28s} {row['messages']:6d} msgs {row['rate_hz']:7.2f} Hz "
                               f"frame '{row['frame_id']}'")
    total = sum(r["messages"] for r in s["topics"].values())
    node.get_logger().info(f"SUMMARY: {s['sim_time_s']:.1f} s sim, {total} messages on "
                           f"{sum(1 for r in s['topics'].values() if r['messages'])}/{len(WATCHED)} "
                           f"topics, robot moved {s['robot_moved_m']:.3f} m"
                           + ("" if s["localization_error_m"] is None else
                              f", localization error {100 * s['localization_error_m']:.1f} cm "
                              f"(max {100 * s['localization_error_max_m']:.1f} cm)")
                           + (", target not seen" if s["target_error_m"] is None else
                              f", target seen {100 * s['target_error_m']:.1f} cm from the truth"))
    if summary_path:
        with open(summary_path, "w", encoding="utf-8") as fh:
            json.dump(s, fh, indent=2)

if __name__ == "__main__":
    main()
