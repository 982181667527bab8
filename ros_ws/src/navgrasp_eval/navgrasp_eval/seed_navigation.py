"""The seed design's navigation, as a comparison baseline for the benchmarks.

Evaluation only, not autonomy: what the seed report (Module 6, "Motion Control &
Planning") describes, rebuilt as pure functions so a benchmark can drive the same worlds
with it and with the planner package.

Planning (``ActionPlanner``): a straight line to the goal; if blocked, one bypass
waypoint beside the obstacle nearest the line's midpoint, perpendicular to the line,
left or right, whichever is inside the room with the most wall margin; no re-check of
the new legs (a second obstacle behind the first still blocks them). A line is blocked
when any of ``LINE_SAMPLES`` points along it is within an obstacle's clearance radius of
its centre: 2.0 m for "the table" (whichever obstacle is farthest from the origin) and
1.0 m for the others.

Control (``move_to_goal``): forward speed ``min(3.0 x distance, 5.0)``, turn rate
``4.0 x heading error`` (wrapped), the pair scaled down together to the wheel limit (as
the bridge's differential drive does); a waypoint counts as reached within
``WAYPOINT_RADIUS``. Added so that it is scored like the planner: a final turn on the
spot to the goal heading (same gain), done within ``HEADING_TOLERANCE``.

Not documented in the report, chosen here: the number of line samples, how far beside
the obstacle the bypass waypoint goes (``BYPASS_MARGIN`` beyond its clearance radius),
the switching radius (the report's FSM section gives 0.2 m; Module 6 gives none), and the
final heading tolerance (the issue's 2 degrees).
"""
from __future__ import annotations

import math
from typing import List, Sequence, Tuple

from navgrasp_common.core.pose import Pose2D, wrap_angle
from navgrasp_common.core.semantic_map import SemanticMap

TABLE_CLEARANCE = 2.0  # m, the seed's radius around "the table"
OBSTACLE_CLEARANCE = 1.0  # m, around every other obstacle
LINE_SAMPLES = 20  # points checked along a line (undocumented in the seed)
BYPASS_MARGIN = 0.5  # m beyond the clearance radius for the bypass waypoint (undocumented)
WAYPOINT_RADIUS = 0.2  # m, the seed's switching radius (report: FSM section, "0.2 m switching radius")
K_DISTANCE = 3.0  # 1/s, forward speed per metre of distance
MAX_SPEED = 5.0  # m/s, the seed's cap (the wheels cap it lower)
K_HEADING = 4.0  # 1/s, turn rate per radian of heading error
HEADING_TOLERANCE = math.radians(2.0)  # rad, the final turn is done within this
WHEEL_RADIUS = 0.1  # m, as in the URDF
WHEEL_TRACK = 0.45  # m
MAX_WHEEL_RATE = 12.0  # rad/s, the wheel joints' velocity limit


def obstacles_with_radii(semantic_map: SemanticMap) -> List[Tuple[float, float, float]]:
    """(x, y, clearance radius) of the seed's obstacle list: the cubes and the table, the one
    farthest from the origin taken for the table (2.0 m), the others 1.0 m."""
    centres = [(o.pose.x, o.pose.y) for o in semantic_map.obstacles]
    centres.append((semantic_map.table.pose.x, semantic_map.table.pose.y))
    far = max(range(len(centres)), key=lambda i: math.hypot(*centres[i]))
    return [(x, y, TABLE_CLEARANCE if i == far else OBSTACLE_CLEARANCE) for i, (x, y) in enumerate(centres)]


def line_blocked(a: Tuple[float, float], b: Tuple[float, float],
                 obstacles: Sequence[Tuple[float, float, float]]) -> bool:
    """The seed's line check: a sample point within an obstacle's clearance radius."""
    for k in range(LINE_SAMPLES + 1):
        t = k / LINE_SAMPLES
        x, y = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
        if any(math.hypot(x - ox, y - oy) < r for ox, oy, r in obstacles):
            return True
    return False


def plan(semantic_map: SemanticMap, start: Pose2D, goal: Pose2D) -> List[Pose2D]:
    """Waypoints (the last one the goal, with its heading): [goal] when the straight line
    is clear, else [bypass, goal] around the obstacle nearest the line's midpoint."""
    obstacles = obstacles_with_radii(semantic_map)
    a, b = (start.x, start.y), (goal.x, goal.y)
    if not line_blocked(a, b, obstacles):
        return [goal]
    mid = ((a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0)
    ox, oy, r = min(obstacles, key=lambda o: math.hypot(o[0] - mid[0], o[1] - mid[1]))
    length = math.hypot(b[0] - a[0], b[1] - a[1])
    if length < 1e-9:
        return [goal]
    nx, ny = -(b[1] - a[1]) / length, (b[0] - a[0]) / length  # left of the line
    walls = semantic_map.room.walls
    offset = r + BYPASS_MARGIN
    candidates = [(ox + side * offset * nx, oy + side * offset * ny) for side in (1.0, -1.0)]

    def wall_margin(p: Tuple[float, float]) -> float:
        return min(p[0] - walls.x_min, walls.x_max - p[0], p[1] - walls.y_min, walls.y_max - p[1])

    inside = [p for p in candidates if walls.contains(*p)]
    best = max(inside or candidates, key=wall_margin)
    if not inside:  # neither fits: the better one, pulled inside the walls
        best = (min(max(best[0], walls.x_min), walls.x_max), min(max(best[1], walls.y_min), walls.y_max))
    heading = math.atan2(b[1] - best[1], b[0] - best[0])
    return [Pose2D(best[0], best[1], heading), goal]


def clip_to_wheels(v: float, omega: float) -> Tuple[float, float]:
    """(v, omega) scaled down together so that no wheel exceeds its rate limit."""
    left = (v - omega * WHEEL_TRACK / 2.0) / WHEEL_RADIUS
    right = (v + omega * WHEEL_TRACK / 2.0) / WHEEL_RADIUS
    peak = max(abs(left), abs(right))
    if peak > MAX_WHEEL_RATE:
        scale = MAX_WHEEL_RATE / peak
        v, omega = v * scale, omega * scale
    return v, omega


def command(pose: Pose2D, waypoints: Sequence[Pose2D], index: int,
            goal_radius: float = WAYPOINT_RADIUS) -> Tuple[float, float, int]:
    """The seed's P controller: (v m/s, omega rad/s, next index).

    ``index`` < len(waypoints): driving to that waypoint (switching within
    ``WAYPOINT_RADIUS``, the last one within ``goal_radius``); == len(waypoints): the
    final turn to the goal heading; > len(waypoints): done, (0, 0).
    """
    n = len(waypoints)
    if index > n or n == 0:
        return 0.0, 0.0, n + 1
    if index == n:
        err = wrap_angle(waypoints[-1].yaw - pose.yaw)
        if abs(err) < HEADING_TOLERANCE:
            return 0.0, 0.0, n + 1
        v, w = clip_to_wheels(0.0, K_HEADING * err)
        return v, w, n
    target = waypoints[index]
    dist = math.hypot(target.x - pose.x, target.y - pose.y)
    radius = goal_radius if index == n - 1 else WAYPOINT_RADIUS
    if dist < radius:
        return command(pose, waypoints, index + 1, goal_radius)
    err = wrap_angle(math.atan2(target.y - pose.y, target.x - pose.x) - pose.yaw)
    v, w = clip_to_wheels(min(K_DISTANCE * dist, MAX_SPEED), K_HEADING * err)
    return v, w, index
