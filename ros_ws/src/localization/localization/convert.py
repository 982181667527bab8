"""Edge converters of the particle filter node: messages -> what the core takes.

The raw CDR readers for /imu and /joint_states are :mod:`navgrasp_common.cdr`'s.
"""
from __future__ import annotations

import math

from sensor_msgs.msg import LaserScan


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
