"""A tilted base: its pitch and roll from the accelerometer, and its scan made level.

Pure numpy. Driven into a wall, the base's wheels climb it: in the simulator the base
stands pitched 10 degrees nose-up while the wheels turn, base_link 2.8 cm off the floor.
The LiDAR, 0.30 m above base_link, is then 5 cm behind base_link's point on the floor,
and a 2-D filter that takes the LiDAR for upright puts base_link 5-6 cm short of the
truth. Standing still, the accelerometer measures gravity alone: specific force
f = g (-sin pitch, cos pitch sin roll, cos pitch cos roll) in base_link (REP 103: pitch
positive nose-down), which gives both angles. :func:`level_scan` then turns each beam and
the sensor's position into the level frame and keeps their horizontal parts.
"""
from __future__ import annotations

import math
from typing import Sequence, Tuple

import numpy as np


def tilt_of(specific_force: Sequence[float]) -> Tuple[float, float]:
    """(pitch, roll) (rad) of a base at rest whose accelerometer reads ``specific_force``
    (3,) m/s^2 in base_link (gravity included)."""
    fx, fy, fz = (float(v) for v in specific_force)
    return math.atan2(-fx, math.hypot(fy, fz)), math.atan2(fy, fz)


def level_scan(ranges: np.ndarray, angles: np.ndarray, pitch: float, roll: float,
               sensor_offset: Sequence[float], sensor_height: float
               ) -> Tuple[np.ndarray, np.ndarray, Tuple[float, float]]:
    """The scan of a sensor ``sensor_height`` (m) above base_link at ``sensor_offset``
    (x, y m) on a base tilted by ``pitch`` and ``roll`` (rad), as an upright sensor would
    report it: (horizontal ranges (B,) m, their bearings (B,) rad in base_link, the
    sensor's horizontal position (x, y) m in base_link's level frame). +inf and NaN
    ranges stay what they are."""
    cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
    rot = np.array([[cp, sp * sr, sp * cr],  # R_y(pitch) @ R_x(roll): base_link -> level
                    [0.0, cr, -sr],
                    [-sp, cp * sr, cp * cr]])
    ox, oy = float(sensor_offset[0]), float(sensor_offset[1])
    pos = rot @ np.array([ox, oy, float(sensor_height)])
    a = np.asarray(angles, dtype=float)
    d = rot[:2, :2] @ np.stack([np.cos(a), np.sin(a)])  # (2, B): horizontal parts of the beams
    scale = np.hypot(d[0], d[1])
    r = np.asarray(ranges, dtype=float)
    return r * scale, np.arctan2(d[1], d[0]), (float(pos[0]), float(pos[1]))
