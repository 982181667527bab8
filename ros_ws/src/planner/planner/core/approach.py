"""How a path ends: a straight final leg along the goal heading, from a staging point.

Pure numpy. A skid-steer base reaches a pose precisely by driving straight into it: a
final turn in place about its instantaneous centre of rotation (``icr_offset`` ahead of
base_link) would move base_link sideways. So every path ends, when there is room, with
a straight leg of at least ``align_distance`` along the goal heading. Beside the table
(the grasp approach puts the base's front 8 cm from the edge, its centre inside the
circumscribed inflation) this is the only way in: the route ends at a staging point
straight back along the goal heading, far enough out that the base may turn there
(:func:`turn_clear`), and the leg from there is checked pose by pose with the oriented
rectangle (:func:`footprint.footprint_clear`; not with the wheel discs, which pass under
the table top's overhang there, see the package README).

Units: metres, radians, ``map`` frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from navgrasp_common.core.pose import Pose2D, wrap_angle

from .costmap import Costmap, FootprintConfig
from .footprint import obstacle_distance_at, poses_clear_mask


@dataclass(frozen=True)
class ApproachConfig:
    align_distance: float = 0.50  # m, the shortest straight final leg along the goal heading
    max_backoff: float = 1.50  # m, the farthest staging point back from the goal
    backoff_step: float = 0.05  # m between staging candidates
    check_step: float = 0.025  # m between footprint checks along the final leg
    icr_offset: float = 0.117  # m, turning on the spot the base rotates about a point this far ahead
    turn_margin: float = 0.06  # m, clearance of the turning footprint at the staging point
    stop_turn_angle: float = 0.10  # rad, a sharper join onto the final leg is a stop and a turn in place
    in_line_min_run: float = 0.30  # m, at such a stop the route's last straight run (at least this long) ends where the base turns
    on_leg_lateral: float = 0.005  # m, a start this close to the final leg's line ...
    on_leg_heading: float = 0.10  # rad, ... and this well aligned drives the leg straight away
    at_goal_distance: float = 0.05  # m, a start this close to the goal only turns on the spot


@dataclass(frozen=True)
class Ending:
    """The end of a path: the free route ends at ``staging`` (heading = the goal's) and a
    straight leg of ``backoff`` m follows; ``staging`` None: the route ends at the goal."""
    staging: Optional[Pose2D]
    backoff: float = 0.0  # m
    direct_leg: bool = False  # the start is on the final leg already: only the leg


def turn_radius(fp: FootprintConfig, icr_offset: float) -> float:
    """Radius (m) of the circle the base (rectangle and wheel discs) sweeps turning in
    place about the point ``icr_offset`` ahead of base_link."""
    return fp.reach_from(icr_offset)


def turn_clear(costmap: Costmap, pose: Pose2D, icr_offset: float, margin: float) -> bool:
    """True when the base may turn in place at ``pose`` whether it turns about base_link
    or about the point ``icr_offset`` ahead: both swept circles, grown by ``margin``, are
    free."""
    return bool(_turnable(costmap, np.array([pose.x]), np.array([pose.y]), math.cos(pose.yaw),
                          math.sin(pose.yaw), icr_offset, margin)[0])


def _turnable(costmap: Costmap, x: np.ndarray, y: np.ndarray, c: float, s: float, icr_offset: float,
              margin: float) -> np.ndarray:
    """(N,) :func:`turn_clear` of the poses at (x, y) heading (c, s) = (cos, sin) yaw: the
    distances exact to the walls, the table and the intact cubes (a lower bound to other
    cells), so the navigator's check of the sweep passes where the base stops there."""
    fp = costmap.cfg.footprint
    return ((obstacle_distance_at(costmap, x, y) >= turn_radius(fp, 0.0) + margin)
            & (obstacle_distance_at(costmap, x + icr_offset * c, y + icr_offset * s)
               >= turn_radius(fp, icr_offset) + margin))


def leg_poses(goal: Pose2D, start_back: float, end_back: float, step: float) -> np.ndarray:
    """(K, 3) poses on the line behind the goal, from ``start_back`` to ``end_back`` m
    back (both included), heading the goal's."""
    n = max(int(math.ceil(abs(end_back - start_back) / step)), 1)
    back = np.linspace(start_back, end_back, n + 1)
    c, s = math.cos(goal.yaw), math.sin(goal.yaw)
    return np.column_stack([goal.x - back * c, goal.y - back * s, np.full(n + 1, goal.yaw)])


def _clear(costmap: Costmap, poses: np.ndarray, margin: float) -> bool:
    return bool(poses_clear_mask(costmap, poses, margin).all())


def _distances_at(costmap: Costmap, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Costmap distance (m) of the cells containing points; 0 outside the grid."""
    g = costmap.geometry
    ix, iy = g.world_to_cell(x, y)
    inside = g.contains(ix, iy)
    out = np.zeros(len(ix))
    out[inside] = costmap.distance()[ix[inside], iy[inside]]
    return out


def _on_leg(costmap: Costmap, start: Pose2D, goal: Pose2D, cfg: ApproachConfig, margin: float) -> bool:
    c, s = math.cos(goal.yaw), math.sin(goal.yaw)
    dx, dy = goal.x - start.x, goal.y - start.y
    along, lateral = c * dx + s * dy, -s * dx + c * dy
    if not (0.0 <= along <= cfg.max_backoff and abs(lateral) <= cfg.on_leg_lateral
            and abs(wrap_angle(goal.yaw - start.yaw)) <= cfg.on_leg_heading):
        return False
    return _clear(costmap, leg_poses(goal, along, 0.0, cfg.check_step), margin)


def choose_ending(costmap: Costmap, start: Pose2D, goal: Pose2D, cfg: ApproachConfig,
                  margin: float) -> Optional[Ending]:
    """The path's ending for ``goal`` (whose footprint is clear), or None when no ending
    works (the goal is in the lethal zone and no straight leg reaches it).

    Preference: the start already on the leg (or at the goal facing its way, or with room
    to turn there); the nearest staging point at least
    ``align_distance`` back where the base may turn, with a clear leg; the farthest such
    point nearer than that; the goal itself when the base may turn there; the nearest
    staging point outside the lethal zone with a clear leg; the goal itself when it is
    outside the lethal zone.
    """
    if _on_leg(costmap, start, goal, cfg, margin):
        return Ending(None, 0.0, direct_leg=True)
    if math.hypot(goal.x - start.x, goal.y - start.y) <= cfg.at_goal_distance:
        if abs(wrap_angle(goal.yaw - start.yaw)) <= cfg.on_leg_heading:
            return Ending(None, 0.0, direct_leg=True)  # there already, facing its way: straight at it
        if turn_clear(costmap, goal, cfg.icr_offset, cfg.turn_margin):
            return Ending(None, 0.0, direct_leg=True)  # there already: only a turn on the spot
    lethal_r = costmap.cfg.lethal_radius
    c, s = math.cos(goal.yaw), math.sin(goal.yaw)
    # the leg's poses every check_step back from the goal, as far as they are clear
    backs = cfg.check_step * np.arange(int(math.floor(cfg.max_backoff / cfg.check_step + 1e-9)) + 1)
    leg = np.column_stack([goal.x - backs * c, goal.y - backs * s, np.full(len(backs), goal.yaw)])
    w = costmap.walls
    fine = ((leg[:, 0] >= w.x_min) & (leg[:, 0] <= w.x_max) & (leg[:, 1] >= w.y_min) & (leg[:, 1] <= w.y_max))
    fine &= poses_clear_mask(costmap, leg, margin)
    bad = np.nonzero(~fine)[0]
    reach = backs[bad[0]] if bad.size else math.inf  # m, a staging point must be nearer than this
    n = int(math.floor(cfg.max_backoff / cfg.backoff_step + 1e-9))
    cand = cfg.backoff_step * np.arange(1, n + 1)
    cand = cand[cand < reach - 1e-9]
    sx, sy = goal.x - cand * c, goal.y - cand * s
    turnable = _turnable(costmap, sx, sy, c, s, cfg.icr_offset, cfg.turn_margin)
    outside_lethal = _distances_at(costmap, sx, sy) >= lethal_r

    def ending(k: int) -> Ending:
        return Ending(Pose2D(float(sx[k]), float(sy[k]), goal.yaw), float(cand[k]))

    long_enough = cand >= cfg.align_distance - 1e-9
    idx = np.nonzero(turnable & long_enough)[0]
    if idx.size:
        return ending(int(idx[0]))
    idx = np.nonzero(turnable)[0]
    if idx.size:  # the longest leg shorter than align_distance
        return ending(int(idx[-1]))
    goal_free = costmap.distance_at(goal.x, goal.y) >= lethal_r
    if goal_free and turn_clear(costmap, goal, cfg.icr_offset, cfg.turn_margin):
        return Ending(None)
    idx = np.nonzero(outside_lethal)[0]
    if idx.size:
        return ending(int(idx[0]))
    return Ending(None) if goal_free else None
