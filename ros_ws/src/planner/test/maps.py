"""Hand-built semantic maps for the planner tests (no simulator import), and a small
exact ray caster standing in for the LiDAR."""
from __future__ import annotations

import math
from typing import Iterable, Sequence, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D
from navgrasp_common.core.semantic_map import Obstacle, Room, SemanticMap, Table, Walls

HALF = 5.0  # m, walls at +-5
TABLE_SIZE = (1.5, 0.8)  # m
TABLE_HEIGHT = 0.625  # m
LEG = 0.06  # m
LEG_INSET = 0.05  # m
CUBE = 0.4  # m
FAR_AWAY = Pose2D(4.0, 4.0, 0.0)  # a table pose out of the way


def table(pose: Pose2D, size: Tuple[float, float] = TABLE_SIZE) -> Table:
    lx, ly = size[0] / 2 - LEG_INSET, size[1] / 2 - LEG_INSET
    legs = tuple(pose.apply(sx * lx, sy * ly) for sx in (-1, 1) for sy in (-1, 1))
    return Table(pose, size, TABLE_HEIGHT, 0.05, LEG, legs)


def box(name: str, x: float, y: float, yaw: float = 0.0, sx: float = CUBE, sy: float = CUBE) -> Obstacle:
    return Obstacle(name, "blue", Pose2D(x, y, yaw), (sx, sy, CUBE), 10.0)


def room_map(table_pose: Pose2D = FAR_AWAY, obstacles: Iterable[Obstacle] = (),
             table_size: Tuple[float, float] = TABLE_SIZE) -> SemanticMap:
    room = Room((2 * HALF, 2 * HALF, 10.0), Walls(-HALF, HALF, -HALF, HALF), 0.1)
    return SemanticMap("map", 0, room, table(table_pose, table_size), tuple(obstacles))


def rect_hits(ox: float, oy: float, dx: np.ndarray, dy: np.ndarray, cx: float, cy: float, yaw: float,
              hx: float, hy: float) -> np.ndarray:
    """Distance along rays (origin, unit directions) to a yawed rectangle; inf if missed."""
    c, s = math.cos(yaw), math.sin(yaw)
    lx, ly = c * (ox - cx) + s * (oy - cy), -s * (ox - cx) + c * (oy - cy)
    ldx, ldy = c * dx + s * dy, -s * dx + c * dy
    with np.errstate(divide="ignore", invalid="ignore"):
        t1x, t2x = (-hx - lx) / ldx, (hx - lx) / ldx
        t1y, t2y = (-hy - ly) / ldy, (hy - ly) / ldy
    tmin = np.maximum(np.minimum(t1x, t2x), np.minimum(t1y, t2y))
    tmax = np.minimum(np.maximum(t1x, t2x), np.maximum(t1y, t2y))
    hit = (tmax >= np.maximum(tmin, 0.0)) & (tmin > 0.0)
    return np.where(hit, tmin, np.inf)


def scan(pose: Pose2D, boxes: Sequence[Tuple[float, float, float, float, float]], n_beams: int = 36,
         range_max: float = 5.0) -> Tuple[np.ndarray, np.ndarray]:
    """(ranges, angles) of a ring LiDAR at ``pose`` in the room with ``boxes`` (cx, cy, yaw,
    hx, hy); +inf beyond ``range_max``."""
    angles = np.arange(n_beams) * 2.0 * math.pi / n_beams - math.pi
    dx, dy = np.cos(pose.yaw + angles), np.sin(pose.yaw + angles)
    with np.errstate(divide="ignore"):
        tx = np.where(dx > 0, (HALF - pose.x) / dx, np.where(dx < 0, (-HALF - pose.x) / dx, np.inf))
        ty = np.where(dy > 0, (HALF - pose.y) / dy, np.where(dy < 0, (-HALF - pose.y) / dy, np.inf))
    r = np.minimum(tx, ty)
    for b in boxes:
        r = np.minimum(r, rect_hits(pose.x, pose.y, dx, dy, *b))
    return np.where(r < range_max, r, np.inf), angles
