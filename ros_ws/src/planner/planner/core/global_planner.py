"""The global planner: a collision-free path from the robot's pose to a goal pose.

Pure Python + numpy. :func:`plan_path` checks the request (a bad one fails with a
:class:`PlanFailure` code and a message, never a path through a wall), chooses how the
path ends (:mod:`approach`), searches the costmap (:func:`search.astar`), shortens and
smooths the result, spaces poses evenly and checks every pose with the oriented
footprint, and the wheel discs up to the final leg (a pose that does not fit: the search
again with a larger lethal radius). The returned :class:`Path` is what the follower tracks:

- ``poses`` (N, 3): base_link [x, y (m), yaw (rad)] in map; ``yaw[k]`` is the direction
  of travel from pose k to k + 1, and the last pose carries the goal's heading.
- ``stops``: indices where the base comes to rest and turns in place to ``yaw[k]`` (the
  start of a straight final leg entered at a sharp angle); the last index is always one.
  The base turns about its turning point (``icr_offset`` ahead), so base_link moves in
  that turn: a stop's pose is where it is after the turn, and the route before a stop
  ends where it is before it (:func:`_turn_in_line`), so the turning point drives
  straight into the place it turns about.
- ``approach_from``: index where the straight final leg along the goal heading begins,
  or None.

Units: metres, radians, ``map`` frame.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D, wrap_angle

from .approach import ApproachConfig, Ending, choose_ending, turn_clear
from .costmap import Costmap
from .footprint import footprint_clear, poses_clear_mask, wheels_clear_mask
from .search import (COARSE_BLOCK, SearchGrid, astar, coarse_components, motion_multiplier, resample, segment_free,
                     shortcut, smooth)


class PlanFailure(enum.Enum):
    """Why no path: the value is the reason code /navigate/status carries."""
    INVALID_START = "invalid_start"  # non-finite start pose
    INVALID_GOAL = "invalid_goal"  # non-finite goal pose
    OUTSIDE_MAP = "outside_map"  # goal (or start) outside the room
    GOAL_IN_OBSTACLE = "goal_in_obstacle"  # the footprint at the goal pose hits an obstacle
    START_BLOCKED = "start_blocked"  # the base is inside the lethal zone and cannot get out
    NO_PATH = "no_path"  # the goal is not reachable from the start
    NO_APPROACH = "no_approach"  # the goal pose fits, but no straight approach reaches it


@dataclass(frozen=True)
class SearchConfig:
    cost_weight: float = 1.0  # motion cost = length (m) x (1 + cost_weight x cost)
    shortcut_tolerance: float = 0.0  # a shortcut may cost this fraction more than the steps it replaces
    smoothing_iterations: int = 4  # Chaikin corner-cutting passes
    smoothing_max_cut: float = 0.30  # m, farthest a corner cut starts from the corner
    path_spacing: float = 0.05  # m between consecutive path poses
    start_escape_radius: float = 0.60  # m, a start in the lethal zone may leave it this far
    footprint_margin: float = 0.03  # m, oriented-footprint clearance required along the path
    connectivity_check_after: int = 3000  # expansions before a coarse test for an unreachable goal
    approach: ApproachConfig = field(default_factory=ApproachConfig)


@dataclass(frozen=True)
class Path:
    poses: np.ndarray  # (N, 3) x, y (m), yaw (rad), see the module doc
    stops: Tuple[int, ...]  # indices where the base stops and turns in place
    goal: Pose2D
    approach_from: Optional[int] = None  # first index of the footprint-checked final leg

    @property
    def length(self) -> float:
        """Length (m) of the polyline."""
        d = np.diff(self.poses[:, :2], axis=0)
        return float(np.hypot(d[:, 0], d[:, 1]).sum())

    def __len__(self) -> int:
        return len(self.poses)


@dataclass(frozen=True)
class PlanResult:
    path: Optional[Path]
    failure: Optional[PlanFailure] = None
    message: str = ""
    expansions: int = 0  # search effort (cells expanded)
    strict: bool = False  # planned with the circumscribed radius lethal (a pose did not fit)

    @property
    def ok(self) -> bool:
        return self.path is not None


def _fail(code: PlanFailure, message: str, expansions: int = 0) -> PlanResult:
    return PlanResult(None, code, message, expansions)


def _escape(costmap: Costmap, blocked: np.ndarray, start: Pose2D, radius: float) -> Optional[np.ndarray]:
    """Nearest (m) cell centre within ``radius`` of the start that is not blocked and is
    reached by a straight line crossing no occupied cell; the start itself if free."""
    g = costmap.geometry
    si, sj = g.world_to_cell(start.x, start.y)
    if g.contains(si, sj) and not blocked[si, sj]:
        return np.array([start.x, start.y])
    r = int(math.ceil(radius / g.resolution))
    ii, jj = np.meshgrid(np.arange(si - r, si + r + 1), np.arange(sj - r, sj + r + 1), indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    ok = g.contains(ii, jj)
    ii, jj = ii[ok], jj[ok]
    free = ~blocked[ii, jj]
    ii, jj = ii[free], jj[free]
    cx, cy = g.cell_to_world(ii, jj)
    cx, cy = np.atleast_1d(cx), np.atleast_1d(cy)
    d = np.hypot(cx - start.x, cy - start.y)
    order = np.argsort(d, kind="stable")
    occupied = costmap.distance() <= 0.0
    origin = (g.origin_x, g.origin_y)
    for k in order:
        if d[k] > radius:
            break
        p = np.array([cx[k], cy[k]])
        if segment_free(occupied, g.resolution, origin, np.array([start.x, start.y]), p):
            return p
    return None


def _free_route(costmap: Costmap, cfg: SearchConfig, mult: np.ndarray, start: Pose2D,
                end: np.ndarray) -> Tuple[Optional[np.ndarray], int, str]:
    """Shortened polyline (K, 2) from the start to ``end`` on ``mult`` (not yet smoothed:
    :func:`_smoothed`), or (None, expansions, reason code)."""
    g = costmap.geometry
    blocked = ~np.isfinite(mult)
    entry = _escape(costmap, blocked, start, cfg.start_escape_radius)
    if entry is None:
        return None, 0, PlanFailure.START_BLOCKED.value
    s = g.world_to_cell(float(entry[0]), float(entry[1]))
    e = g.world_to_cell(float(end[0]), float(end[1]))
    if blocked[e]:
        return None, 0, PlanFailure.NO_PATH.value

    def connected() -> bool:  # coarse blocks: a cheap proof that no path exists
        labels = costmap.memo(("components", id(mult)), lambda: coarse_components(blocked))
        return bool(labels[s[0] // COARSE_BLOCK, s[1] // COARSE_BLOCK]
                    == labels[e[0] // COARSE_BLOCK, e[1] // COARSE_BLOCK])

    # from the end: a goal in a pocket is exhausted quickly; a start in one is caught
    # by the connectivity check after a budget of expansions
    search_grid = costmap.memo(("grid", id(mult)), lambda: SearchGrid.of(mult))
    res = astar(search_grid, e, s, g.resolution, cfg.connectivity_check_after, connected)
    if res.cells is None:
        return None, res.expansions, PlanFailure.NO_PATH.value
    cells = res.cells[::-1]
    cx, cy = g.cell_to_world(cells[:, 0], cells[:, 1])
    pts = np.column_stack([np.atleast_1d(cx), np.atleast_1d(cy)])
    pts[0], pts[-1] = entry, end
    origin = (g.origin_x, g.origin_y)
    pts = shortcut(pts, mult, g.resolution, origin, cfg.shortcut_tolerance)
    start_xy = np.array([start.x, start.y])
    if np.hypot(*(entry - start_xy)) > 1e-9:  # escaped from the lethal zone: keep that leg
        pts = np.vstack([start_xy, pts])
    return pts, res.expansions, ""


def _smoothed(costmap: Costmap, cfg: SearchConfig, mult: np.ndarray, pts: np.ndarray) -> np.ndarray:
    g = costmap.geometry
    return smooth(pts, ~np.isfinite(mult), g.resolution, (g.origin_x, g.origin_y), cfg.smoothing_iterations,
                  cfg.smoothing_max_cut)


def _turn_in_line(pts: np.ndarray, stop: np.ndarray, yaw_after: float, icr_offset: float,
                  min_run: float) -> Optional[np.ndarray]:
    """The route ``pts`` (K, 2) ending at ``stop``, where the base turns on the spot to
    ``yaw_after``, with its end moved to where base_link is before that turn: the base
    turns about the point ``icr_offset`` ahead of base_link, so it ends at ``stop`` only
    when it turns about T = stop + icr_offset u(yaw_after), which lies ahead of base_link
    before the turn, on the heading it arrives with (phi): base_link is at T - icr_offset
    u(phi) then. Moving the end there keeps the turning point's path straight into T
    (without it, the turning point's path kinks sideways at its end by up to icr_offset
    and the follower curves to it, so the turn starts off the checked place). The route's
    last ``min_run`` m (at least) become one straight segment to that end, from the last
    vertex B that far before it, or from the start (B, base_link and T on one line); None
    when base_link is there already."""
    target = stop + icr_offset * np.array([math.cos(yaw_after), math.sin(yaw_after)])
    for j in range(len(pts) - 2, -1, -1):  # the last vertex B at least min_run before the new end
        run = target - pts[j]
        length = float(np.hypot(*run))
        if length - icr_offset >= (min_run if j > 0 else 1e-3):  # from the start itself any run will do
            # B, base_link and P on one line: P at T, base_link icr_offset behind it
            return np.vstack([pts[:j + 1], target - icr_offset * run / length])
    return None


def _assemble(cfg: SearchConfig, free_pts: np.ndarray, ending: Ending, goal: Pose2D,
              in_line: bool = False) -> Path:
    """Free route + straight final leg -> Path. ``in_line``: the route ends where base_link
    is before the turn onto the leg (:func:`_turn_in_line`), and the path jumps from there to
    the staging point, which that turn moves base_link to."""
    spacing = cfg.path_spacing
    free = resample(free_pts, spacing) if len(free_pts) > 1 else np.zeros((0, 3))
    if ending.staging is None:
        poses = free if len(free) else np.array([[goal.x, goal.y, goal.yaw]])
        poses = poses.copy()
        poses[-1] = (goal.x, goal.y, goal.yaw)
        return Path(_frozen(poses), (len(poses) - 1,), goal, None)
    leg = resample(np.array([[ending.staging.x, ending.staging.y], [goal.x, goal.y]]), spacing)
    leg[:, 2] = goal.yaw
    if len(free) > 1:
        head = free if in_line else free[:-1]
        stop_index = len(head)
        poses = np.vstack([head, leg])
        turn = abs(wrap_angle(goal.yaw - float(head[-1, 2])))
    else:
        stop_index = 0
        poses = leg
        turn = math.pi  # starting the leg: the follower aligns first anyway
    stops = (stop_index, len(poses) - 1) if turn > cfg.approach.stop_turn_angle else (len(poses) - 1,)
    return Path(_frozen(poses), stops, goal, stop_index)


def _routes(costmap: Costmap, cfg: SearchConfig, mult: np.ndarray, raw: np.ndarray, ending: Ending,
            goal: Pose2D) -> List[Tuple[Path, np.ndarray]]:
    """The paths to try, in order, each with its smoothed route, from the shortened route
    ``raw`` to the ending's staging point: with the route ending in line with the turn
    there (when it is a stop and the route allows), then the route to the staging point."""
    smooth_plain = _smoothed(costmap, cfg, mult, raw)
    plain = _assemble(cfg, smooth_plain, ending, goal)
    a = cfg.approach
    if ending.staging is None or len(plain.stops) < 2 or plain.stops[0] == 0:
        return [(plain, smooth_plain)]
    moved = _turn_in_line(raw, raw[-1], goal.yaw, a.icr_offset, a.in_line_min_run)
    if moved is None:
        return [(plain, smooth_plain)]
    smooth_moved = _smoothed(costmap, cfg, mult, moved)
    in_line = _assemble(cfg, smooth_moved, ending, goal, in_line=True)
    return [(in_line, smooth_moved), (plain, smooth_plain)] if len(in_line.stops) > 1 else [(plain, smooth_plain)]


def _frozen(a: np.ndarray) -> np.ndarray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def _way_out(costmap: Costmap, start: Pose2D, pts: np.ndarray, path: Path, margin: float,
             fits: np.ndarray) -> int:
    """Index of the first path pose the footprint check applies to. A start where the
    footprint may not turn clear of what is near (beside the table after a grasp, wedged
    between the table and a wall) has its way out exempt: the first leg of the route and
    every pose before the footprint first fits (the route keeps the base's centre out of
    the lethal zone there). ``fits``: the footprint check of every path pose."""
    near = costmap.cfg.footprint.circumscribed_radius + margin
    if costmap.distance_at(start.x, start.y) >= near or len(pts) < 2:
        return 0
    escape = float(np.hypot(pts[1, 0] - start.x, pts[1, 1] - start.y))
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path.poses[:, :2], axis=0).T))])
    skip = int(np.searchsorted(along, escape + 1e-9, side="right"))
    first_fit = int(np.argmax(fits)) if fits.any() else len(fits)
    return max(skip, first_fit)


def route_cost(costmap: Costmap, xy: np.ndarray, cost_weight: float) -> float:
    """The search's motion cost of a polyline (K, 2): each segment's length x (1 +
    ``cost_weight`` x the mean cost of its end points' cells)."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(xy) < 2:
        return 0.0
    g = costmap.geometry
    ix, iy = g.world_to_cell(xy[:, 0], xy[:, 1])
    inside = g.contains(ix, iy)
    cost = np.ones(len(xy))
    cost[inside] = costmap.cost()[ix[inside], iy[inside]]
    lengths = np.hypot(*np.diff(xy, axis=0).T)
    return float((lengths * (1.0 + cost_weight * 0.5 * (cost[:-1] + cost[1:]))).sum())


def plan_path(costmap: Costmap, start: Pose2D, goal: Pose2D,
              cfg: Optional[SearchConfig] = None) -> PlanResult:
    """A path from ``start`` to ``goal`` (base_link poses in map), or the reason there is none."""
    cfg = cfg or SearchConfig()
    if not start.is_finite():
        return _fail(PlanFailure.INVALID_START, f"start pose is not finite: {start}")
    if not goal.is_finite():
        return _fail(PlanFailure.INVALID_GOAL, f"goal pose is not finite: {goal}")
    if not costmap.in_room(goal.x, goal.y):
        return _fail(PlanFailure.OUTSIDE_MAP, f"goal ({goal.x:.2f}, {goal.y:.2f}) m is outside the room")
    if not costmap.in_room(start.x, start.y):
        return _fail(PlanFailure.OUTSIDE_MAP, f"start ({start.x:.2f}, {start.y:.2f}) m is outside the room")
    goal = Pose2D(goal.x, goal.y, wrap_angle(goal.yaw))
    margin = cfg.footprint_margin
    if not footprint_clear(costmap, goal, margin):
        inside = costmap.distance_at(goal.x, goal.y) <= 0.0
        what = "inside an obstacle" if inside else "where the footprint hits an obstacle"
        return _fail(PlanFailure.GOAL_IN_OBSTACLE, f"goal ({goal.x:.2f}, {goal.y:.2f}, "
                     f"{math.degrees(goal.yaw):.0f} deg) is {what}")
    mult = costmap.memo(("mult", cfg.cost_weight),
                        lambda: motion_multiplier(costmap.cost(), costmap.lethal(), cfg.cost_weight))
    ending = choose_ending(costmap, start, goal, cfg.approach, margin)
    if ending is None:
        return _fail(PlanFailure.NO_APPROACH, f"no straight, clear approach to ({goal.x:.2f}, "
                     f"{goal.y:.2f}) along its heading {math.degrees(goal.yaw):.0f} deg")
    if ending.direct_leg:  # the start is on the final leg already
        leg = resample(np.array([[start.x, start.y], [goal.x, goal.y]]), cfg.path_spacing)
        leg[:, 2] = goal.yaw
        return PlanResult(Path(_frozen(leg), (len(leg) - 1,), goal, 0))
    end = np.array([ending.staging.x, ending.staging.y]) if ending.staging else np.array([goal.x, goal.y])
    expansions = 0
    fp = costmap.cfg.footprint
    # lethal radii, tried in turn while a path pose does not fit: the costmap's; the
    # wheels' sideways reach plus the margin (the wheels clear what the base drives past);
    # the circumscribed radius (clear at any heading)
    radii = (None, fp.half_width_with_wheels + margin, fp.circumscribed_radius + costmap.cfg.lethal_margin)
    for r in radii:
        strict = r is not None
        grid = mult
        if strict:
            grid = costmap.memo(("strict", cfg.cost_weight, r),
                                lambda: np.where(costmap.distance() < r, np.inf, mult))
        pts, n, code = _free_route(costmap, cfg, grid, start, end)
        expansions += n
        if pts is None:
            if strict:
                break
            reason = PlanFailure(code)
            where = ("the start is in the lethal zone with no way out"
                     if reason is PlanFailure.START_BLOCKED else "no route to the goal")
            return _fail(reason, f"{where} (start ({start.x:.2f}, {start.y:.2f}), goal "
                         f"({goal.x:.2f}, {goal.y:.2f}))", expansions)
        for path, route_pts in _routes(costmap, cfg, grid, pts, ending, goal):
            # the rectangle everywhere; the wheel discs up to the final leg ``margin`` clear of
            # everything, on it (beside the table, where they pass under the top) clear of the
            # legs, the walls and the cubes
            fits = poses_clear_mask(costmap, path.poses, margin)
            route = len(path.poses) if path.approach_from is None else path.approach_from
            fits[:route] &= wheels_clear_mask(costmap, path.poses[:route], margin)
            fits[route:] &= wheels_clear_mask(costmap, path.poses[route:], 0.0, under_top=True)
            if fits[_way_out(costmap, start, route_pts, path, margin, fits):].all():
                return PlanResult(path, expansions=expansions, strict=strict)
    return _fail(PlanFailure.NO_PATH, f"no route where the footprint fits (start ({start.x:.2f}, "
                 f"{start.y:.2f}), goal ({goal.x:.2f}, {goal.y:.2f}))", expansions)


__all__ = ["PlanFailure", "SearchConfig", "Path", "PlanResult", "plan_path", "route_cost", "turn_clear"]
