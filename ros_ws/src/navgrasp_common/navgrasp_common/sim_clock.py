"""One /clock reader per node: the node's own reliable subscription sets its ROS clock.

With ``use_sim_time`` rclpy's TimeSource subscribes to /clock itself (best effort, depth
1), beside the reliable reader a lockstep node has anyway (its participant's, its
:class:`~navgrasp_common.clock_guard.ClockGuard`'s). Two readers per node double what the
leader sends each instant and what the node takes. :func:`take_over_sim_clock` removes the
TimeSource's reader and returns the function the node's own /clock callback calls with
every stamp, before it handles the instant: the node's clock then reads exactly the
instant it is handling, whatever order the executor serves callbacks in.
"""
from __future__ import annotations

from typing import Callable

from rclpy.clock import ClockType
from rclpy.node import Node
from rclpy.time import Time


def take_over_sim_clock(node: Node) -> Callable[[int], None]:
    """``feed(stamp_ns)`` setting ``node``'s ROS clock (a no-op without use_sim_time); the
    TimeSource's own /clock reader is gone from then on. rclpy offers no public way to
    hand its TimeSource a message, so this reaches its private reader and callback."""
    source = node._time_source  # noqa: SLF001 (rclpy keeps the node's TimeSource private)
    if not source.ros_time_is_active:
        return _ignore
    if source._clock_sub is not None:  # noqa: SLF001
        node.destroy_subscription(source._clock_sub)  # noqa: SLF001
        source._clock_sub = None  # noqa: SLF001

    def feed(stamp_ns: int) -> None:
        t = Time(nanoseconds=stamp_ns, clock_type=ClockType.ROS_TIME)
        source._last_time_set = t  # noqa: SLF001 (what a clock attached later starts from)
        for clock in source._associated_clocks:  # noqa: SLF001
            clock.set_ros_time_override(t)

    return feed


def _ignore(stamp_ns: int) -> None:
    """use_sim_time is off: the node's clock is the system's."""
