"""Where the robot looks and where it heads first: poses from the table in the semantic
map (pure functions, map frame, m and rad)."""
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


def head_start(table: Table, target_xy, distance: float) -> Pose2D:
    """The pose ``distance`` m out from the table's long edge nearest the target, level with
    the target along it (within the edge), facing the table: where NAVIGATE heads while
    arm_control is still placing the base."""
    lx, ly = table.to_local(float(target_xy[0]), float(target_xy[1]))
    half_l, half_d = table.size[0] / 2.0, table.size[1] / 2.0
    side = 1.0 if ly >= 0.0 else -1.0
    return table.pose.compose(Pose2D(max(-half_l, min(half_l, lx)), side * (half_d + distance), -side * math.pi / 2))


def moved(a: Pose2D, b: Pose2D, metres: float, radians: float) -> bool:
    """True when ``a`` and ``b`` differ by more than ``metres`` or ``radians``."""
    return math.hypot(a.x - b.x, a.y - b.y) > metres or abs(wrap_angle(a.yaw - b.yaw)) > radians
