"""Where the robot looks and where it stops short: poses from the table
in the semantic map (pure functions, map frame, m and rad)."""
from __future__ import annotations

import math
from typing import List

from navgrasp_common.core.pose import Pose2D, wrap_angle
from navgrasp_common.core.semantic_map import Table, Walls


def facing(x: float, y: float, tx: float, ty: float) -> Pose2D:
    """The pose at (x, y) looking at (tx, ty)."""
    return Pose2D(x, y, math.atan2(ty - y, tx - x))


def search_viewpoints(table: Table, walls: Walls, robot: Pose2D, distance: float,
                      margin: float) -> List[Pose2D]:
    """The poses SEARCH visits, in order: where the robot stands, turned to the table; then
    the four sides of the table at ``distance`` from its centre, facing it, nearest first,
    those within ``margin`` of a wall left out."""
    cx, cy = table.pose.x, table.pose.y
    sides = []
    for k in range(4):
        a = table.pose.yaw + k * math.pi / 2
        x, y = cx + distance * math.cos(a), cy + distance * math.sin(a)
        if walls.contains(x, y, margin):
            sides.append(facing(x, y, cx, cy))
    sides.sort(key=lambda p: math.hypot(p.x - robot.x, p.y - robot.y))
    return [facing(robot.x, robot.y, cx, cy)] + sides


def standoff(goal: Pose2D, distance: float) -> Pose2D:
    """``goal`` moved back ``distance`` along its heading (the pose before the last, straight
    approach)."""
    return Pose2D(goal.x - distance * math.cos(goal.yaw), goal.y - distance * math.sin(goal.yaw), goal.yaw)


def standoff_distance(goal: Pose2D, walls: Walls, nominal: float, room: float, least: float = 0.1) -> float:
    """How far behind ``goal`` NAVIGATE stops: ``nominal``, less where the wall behind
    leaves under ``room`` m beyond it; 0 (no standoff) when that is below ``least``."""
    d = min(nominal, walls.room_behind(goal.x, goal.y, goal.yaw) - room)
    return d if d >= least else 0.0


def moved(a: Pose2D, b: Pose2D, metres: float, radians: float) -> bool:
    """True when ``a`` and ``b`` differ by more than ``metres`` or ``radians``."""
    return math.hypot(a.x - b.x, a.y - b.y) > metres or abs(wrap_angle(a.yaw - b.yaw)) > radians
