"""The base's oriented rectangular footprint against the costmap's obstacles.

Pure numpy. The circle tests of the search (the base centre's distance to obstacles)
are exact for any heading only beyond the circumscribed radius; close to the table,
where a grasp needs the base, the rectangle at its actual heading decides. A footprint
is checked with separating-axis tests, exactly, against the walls' inner faces, the
table's rectangles (top and legs) and the cubes still intact, and against the square of
every other occupied cell (what is left of a partly cleared cube, live and blocked
marks); vectorised over many poses at once.

Units: metres, radians, ``map`` frame.
"""
from __future__ import annotations

import math
from typing import Iterable, Optional

import numpy as np
from navgrasp_common.core.pose import Pose2D

from .costmap import TABLE_TOP, Costmap, FootprintConfig, rect_distance, truncated_distance, wall_distance

TOUCH_EPS = 1e-9  # m, shapes must overlap by more than this to collide


def footprint_corners(pose: Pose2D, fp: FootprintConfig, margin: float = 0.0,
                      front: Optional[float] = None) -> np.ndarray:
    """(4, 2) map corners of the footprint at ``pose``, grown by ``margin`` (m) on each side;
    ``front`` (m) overrides its forward extent."""
    f = (fp.front if front is None else front) + margin
    r, w = fp.rear + margin, fp.half_width + margin
    local = np.array([[f, w], [-r, w], [-r, -w], [f, -w]])
    return pose.apply_points(local)


def _boxes_clear(costmap: Costmap, poses: np.ndarray, x_min: float, x_max: float, half_width: float,
                 table_x_max: float) -> np.ndarray:
    """(N,) True where the rectangle [x_min, x_max] x [-half_width, half_width] of each
    pose (N, 3) misses the walls, the table (checked out to ``table_x_max``) and every
    occupied cell of the cell layers."""
    x, y, yaw = poses[:, 0], poses[:, 1], poses[:, 2]
    c, s = np.cos(yaw), np.sin(yaw)
    hl, hw = (x_max - x_min) / 2.0, half_width
    mid = (x_max + x_min) / 2.0
    ok = np.ones(len(poses), dtype=bool)
    # walls: every corner strictly inside the inner faces
    w = costmap.walls
    for lx, ly in ((x_max, hw), (x_min, hw), (x_min, -hw), (x_max, -hw)):
        cx, cy = x + c * lx - s * ly, y + s * lx + c * ly
        ok &= (cx > w.x_min) & (cx < w.x_max) & (cy > w.y_min) & (cy < w.y_max)
    # the table (out to table_x_max) and the intact cubes, exact rectangles
    t_hl, t_mid = (table_x_max - x_min) / 2.0, (table_x_max + x_min) / 2.0
    ok &= _rects_separate(costmap.static_rects, x + c * t_mid, y + s * t_mid, c, s, t_hl, hw)
    ok &= _rects_separate(costmap.intact_cube_rects(), x + c * mid, y + s * mid, c, s, hl, hw)
    # the other occupied cells (partly cleared cubes, live and blocked marks), as squares
    g = costmap.geometry
    reach = math.hypot(max(abs(x_max), abs(x_min)), hw)
    ix0, iy0 = g.world_to_cell(float(x.min()) - reach, float(y.min()) - reach)
    ix1, iy1 = g.world_to_cell(float(x.max()) + reach, float(y.max()) + reach)
    ix0, iy0 = max(ix0, 0), max(iy0, 0)
    ix1, iy1 = min(ix1, g.nx - 1), min(iy1, g.ny - 1)
    if ix1 < ix0 or iy1 < iy0:
        return ok
    oi, oj = np.nonzero(costmap.cell_obstacles()[ix0:ix1 + 1, iy0:iy1 + 1])
    if oi.size == 0:
        return ok
    qx, qy = g.cell_to_world(oi + ix0, oj + iy0)
    half = g.resolution / 2.0
    bx, by = (x + c * mid)[:, None], (y + s * mid)[:, None]  # (N, 1) box centres
    cc, ss = c[:, None], s[:, None]
    dx, dy = np.atleast_1d(qx)[None, :] - bx, np.atleast_1d(qy)[None, :] - by  # (N, K)
    ac, as_ = np.abs(cc), np.abs(ss)
    hit = ((np.abs(dx) < hl * ac + hw * as_ + half - TOUCH_EPS)
           & (np.abs(dy) < hl * as_ + hw * ac + half - TOUCH_EPS)
           & (np.abs(cc * dx + ss * dy) < hl + half * (ac + as_) - TOUCH_EPS)
           & (np.abs(-ss * dx + cc * dy) < hw + half * (ac + as_) - TOUCH_EPS))
    return ok & ~hit.any(axis=1)


def _rects_separate(rects, ax, ay, c, s, hl: float, hw: float) -> np.ndarray:
    """(N,) True where boxes (centres ax, ay, headings cos c / sin s, half extents hl, hw)
    miss every rectangle of ``rects`` (separating axes: the box's two, the rectangle's two)."""
    ok = np.ones(len(ax), dtype=bool)
    for rect in rects:
        rc, rs = math.cos(rect.yaw), math.sin(rect.yaw)
        dx, dy = rect.cx - ax, rect.cy - ay
        cross_c = np.abs(c * rc + s * rs)  # |cos| of the angle between the two frames
        cross_s = np.abs(-s * rc + c * rs)
        sep = np.abs(c * dx + s * dy) >= hl + rect.hx * cross_c + rect.hy * cross_s - TOUCH_EPS
        sep |= np.abs(-s * dx + c * dy) >= hw + rect.hx * cross_s + rect.hy * cross_c - TOUCH_EPS
        sep |= np.abs(rc * dx + rs * dy) >= rect.hx + hl * cross_c + hw * cross_s - TOUCH_EPS
        sep |= np.abs(-rs * dx + rc * dy) >= rect.hy + hl * cross_s + hw * cross_c - TOUCH_EPS
        ok &= sep
    return ok


def _as_poses(poses) -> np.ndarray:
    return np.asarray(poses, dtype=float).reshape(-1, 3)


def region_clear(costmap: Costmap, pose: Pose2D, x_min: float, x_max: float, half_width: float,
                 table_x_max: Optional[float] = None) -> bool:
    """True when the rectangle ``[x_min, x_max] x [-half_width, half_width]`` of the
    frame ``pose`` (m) touches no wall, no part of the table (checked out to
    ``table_x_max``, default ``x_max``) and no occupied cell of the cube, live or
    blocked layers."""
    if not pose.is_finite():
        return False
    if x_max <= x_min or half_width <= 0.0:
        return True  # an empty region
    t_max = x_max if table_x_max is None else max(table_x_max, x_max)
    return bool(_boxes_clear(costmap, _as_poses([pose.x, pose.y, pose.yaw]), x_min, x_max, half_width, t_max)[0])


def footprint_clear(costmap: Costmap, pose: Pose2D, margin: float = 0.0) -> bool:
    """True when the base's rectangle at ``pose``, grown by ``margin`` (m), touches no
    wall, no part of the table (the top's footprint with the forward extent
    ``table_front``, the legs) and no occupied cell of the cube, live or blocked layers."""
    return bool(poses_clear_mask(costmap, _as_poses([pose.x, pose.y, pose.yaw]), margin, fast=False)[0])


def poses_clear_mask(costmap: Costmap, poses: np.ndarray, margin: float = 0.0, fast: bool = True) -> np.ndarray:
    """:func:`footprint_clear` of (N, 3) poses [x, y, yaw] -> (N,) bool. With ``fast``,
    poses whose cell is farther from every obstacle than the footprint's circumscribed
    radius (plus the margin and half a cell diagonal, the most a point is from its cell's
    centre) are clear at any heading and skip the exact test."""
    p = _as_poses(poses)
    out = np.zeros(len(p), dtype=bool)
    if len(p) == 0:
        return out
    fp = costmap.cfg.footprint
    front, rear, hw = fp.front + margin, fp.rear + margin, fp.half_width + margin
    table_front = max(fp.table_front, fp.front) + margin
    g = costmap.geometry
    finite = np.all(np.isfinite(p), axis=1)
    todo = finite.copy()
    if fast:
        ix, iy = g.world_to_cell(np.where(finite, p[:, 0], 0.0), np.where(finite, p[:, 1], 0.0))
        inside = finite & g.contains(ix, iy)
        d = np.zeros(len(p))
        d[inside] = costmap.distance()[ix[inside], iy[inside]]
        reach = math.hypot(max(front, rear, table_front), hw)
        # a cell's distance is a lower bound (clipped, or to cell squares) at its centre
        far = inside & (d >= reach + g.resolution / math.sqrt(2.0))
        out[far] = True
        todo &= ~far
    if todo.any():
        out[todo] = _boxes_clear(costmap, p[todo], -rear, front, hw, table_front)
    return out


def poses_clear(costmap: Costmap, poses: Iterable[Pose2D], margin: float = 0.0) -> bool:
    """:func:`footprint_clear` for every pose."""
    arr = np.array([[q.x, q.y, q.yaw] for q in poses], dtype=float).reshape(-1, 3)
    return bool(poses_clear_mask(costmap, arr, margin).all())


def obstacle_distance_at(costmap: Costmap, x: np.ndarray, y: np.ndarray, under_top: bool = False) -> np.ndarray:
    """(N,) a lower bound (m) of the distance from map points to the nearest obstacle:
    exact to the walls, the table's rectangles (``under_top``: its legs only, for what
    passes under the top) and the intact cubes; to the other occupied cells the distance
    of the point's cell less half a cell diagonal (0 outside the grid). Clipped at the
    inflation radius."""
    x, y = np.atleast_1d(np.asarray(x, dtype=float)), np.atleast_1d(np.asarray(y, dtype=float))
    cap = costmap.cfg.inflation_radius
    d = np.minimum(wall_distance(x, y, costmap.walls), cap)
    static = tuple(r for r in costmap.static_rects if not (under_top and r.name == TABLE_TOP))
    for rect in static + costmap.intact_cube_rects():
        d = np.minimum(d, rect_distance(x, y, rect))
    cells = costmap.cell_obstacles()
    if cells.any():
        grid = costmap.memo(("cell_distance",), lambda: truncated_distance(cells, costmap.resolution, cap))
        g = costmap.geometry
        ix, iy = g.world_to_cell(x, y)
        inside = g.contains(ix, iy)
        dc = np.zeros(len(x))
        dc[inside] = np.maximum(grid[ix[inside], iy[inside]] - g.resolution / math.sqrt(2.0), 0.0)
        d = np.minimum(d, dc)
    return d


def wheels_clear_mask(costmap: Costmap, poses: np.ndarray, margin: float = 0.0,
                      under_top: bool = False) -> np.ndarray:
    """(N,) True where the base's four wheel discs (``FootprintConfig.wheel_*``) at each
    pose [x, y, yaw] are at least ``margin`` (m) from every obstacle
    (:func:`obstacle_distance_at`; ``under_top``: the table's legs, not its top)."""
    p = _as_poses(poses)
    fp = costmap.cfg.footprint
    if len(p) == 0 or fp.wheel_radius <= 0.0:
        return np.ones(len(p), dtype=bool)
    w = fp.wheel_centres()
    c, s = np.cos(p[:, 2])[:, None], np.sin(p[:, 2])[:, None]
    wx = p[:, 0:1] + c * w[:, 0] - s * w[:, 1]
    wy = p[:, 1:2] + s * w[:, 0] + c * w[:, 1]
    d = obstacle_distance_at(costmap, wx.ravel(), wy.ravel(), under_top).reshape(wx.shape)
    return (d >= fp.wheel_radius + margin).all(axis=1)


def base_clear_mask(costmap: Costmap, poses: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """(N,) True where both the footprint rectangle (:func:`poses_clear_mask`) and the wheel
    discs (:func:`wheels_clear_mask`) at each pose are ``margin`` clear."""
    return poses_clear_mask(costmap, poses, margin) & wheels_clear_mask(costmap, poses, margin)


def body_headings(poses: np.ndarray, icr_offset: float, window: int = 5) -> np.ndarray:
    """(N,) the heading the base must have at each path pose (N, 3) for base_link to stay
    on the path while the turning point P, ``icr_offset`` ahead, moves like a unicycle
    (its velocity along the heading). On an arc of radius R, P runs on the arc of radius
    sqrt(R^2 - icr^2) inside it and the heading leads the path's direction by
    asin(icr / R); with the path's own direction the base would run
    sqrt(R^2 + 2 icr^2) - R wide once settled (4.3 cm at R = 0.3 m). The curvature is the change of
    direction per metre between poses, averaged over ``window`` poses."""
    yaw = np.asarray(poses[:, 2], dtype=float)
    if len(poses) < 3 or icr_offset == 0.0:
        return yaw.copy()
    step = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    turn = np.angle(np.exp(1j * np.diff(yaw)))  # wrapped change between consecutive directions
    kappa = np.zeros(len(yaw))
    kappa[1:] = turn / np.maximum(step, 1e-6)
    kappa[-1] = 0.0  # the last pose carries the goal's (or the stop's) heading, not a direction
    if 1 < window <= len(kappa):
        kappa = np.convolve(kappa, np.ones(window) / window, mode="same")
    return yaw + np.arcsin(np.clip(icr_offset * kappa, -0.9, 0.9))


def path_headings(poses: np.ndarray, stops, icr_offset: float) -> np.ndarray:
    """(N,) :func:`body_headings` of a path's poses (N, 3), leg by leg between its stops
    (the indices where it turns on the spot); the stops and the path's first pose keep
    their own heading."""
    poses = np.asarray(poses, dtype=float)
    out = poses[:, 2].copy()
    first = 0
    for stop in stops:
        if stop - first >= 2:
            out[first + 1:stop] = body_headings(poses[first:stop + 1], icr_offset)[1:-1]
        first = stop
    return out


def turn_poses(pose: Pose2D, turn_to: float, centre_x: float, step: float) -> np.ndarray:
    """(K, 3) base_link poses turning on the spot from ``pose`` to heading ``turn_to``
    (the short way) about the point ``centre_x`` m ahead of base_link, every ``step``
    rad or finer, both ends included."""
    delta = math.atan2(math.sin(turn_to - pose.yaw), math.cos(turn_to - pose.yaw))
    n = max(int(math.ceil(abs(delta) / step)), 1)
    yaw = pose.yaw + np.linspace(0.0, delta, n + 1)
    cx, cy = pose.apply(centre_x, 0.0)
    return np.column_stack([cx - centre_x * np.cos(yaw), cy - centre_x * np.sin(yaw), yaw])


def turn_sweep_clear(costmap: Costmap, pose: Pose2D, turn_to: float, centre_x: float, margin: float,
                     step: float = math.radians(3.0)) -> bool:
    """True when turning on the spot from ``pose`` to heading ``turn_to`` about the point
    ``centre_x`` m ahead keeps the footprint rectangle and the wheel discs ``margin`` (m)
    clear of everything, checked every ``step`` rad (a point 0.45 m out moves off the
    chord between two checks by 0.45 (1 - cos(step / 2)), 0.15 mm at 3 degrees)."""
    if not pose.is_finite():
        return False
    fp = costmap.cfg.footprint
    cx, cy = pose.apply(centre_x, 0.0)
    reach = fp.reach_from(centre_x) + margin
    if float(obstacle_distance_at(costmap, np.array([cx]), np.array([cy]))[0]) >= reach:
        return True  # the whole swept circle is free
    poses = turn_poses(pose, turn_to, centre_x, step)
    return bool(base_clear_mask(costmap, poses, margin).all())
