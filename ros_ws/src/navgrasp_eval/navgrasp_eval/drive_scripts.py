"""Scripted base commands keyed on sim time, shared by the system tests."""
from __future__ import annotations

from typing import Callable, List, Tuple

from geometry_msgs.msg import TwistStamped
from rclpy.node import Node
from navgrasp_common import qos


Segment = Tuple[float, float, float, float]  # t_start, t_end (sim s), v (m/s), omega (rad/s)

# straight run, turn in place, arc, stop
MIXED: List[Segment] = [(1.0, 3.0, 0.3, 0.0), (3.0, 5.0, 0.0, 0.6), (5.0, 7.0, 0.25, 0.4)]

# spawned WALL_PRESS_GAP m (base front to wall) square to a wall: 0.3 m/s into it for 6 s
# (about 3 s of them held against it with the wheels turning), then 0.4 m straight back
WALL_PRESS_GAP = 0.6  # m
WALL_PRESS: List[Segment] = [(0.5, 6.5, 0.3, 0.0), (7.0, 9.0, -0.2, 0.0)]


def command_at(t: float, segments: List[Segment]) -> Tuple[float, float]:
    for t0, t1, v, w in segments:
        if t0 <= t < t1:
            return v, w
    return 0.0, 0.0


def cmd_vel_driver(node: Node, segments: List[Segment]) -> Callable[[int], None]:
    """on_instant callback publishing /cmd_vel for the segment active at each instant."""
    pub = node.create_publisher(TwistStamped, "/cmd_vel", qos.COMMAND)

    def on_instant(stamp_ns: int) -> None:
        v, w = command_at(stamp_ns / 1e9, segments)
        msg = TwistStamped()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        msg.header.frame_id = "base_link"
        msg.twist.linear.x, msg.twist.angular.z = v, w
        pub.publish(msg)

    return on_instant
