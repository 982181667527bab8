"""Progress watch and recovery: is the base stuck, and how does it get out.

Pure Python + numpy. The seed's rule: less than ``min_progress`` (0.1 m) of travel in
``window_s`` (2 sim-s) while commanded to move is stuck. Only time spent commanded to
drive (|v| >= ``moving_speed``) counts, and a stop (the follower aligning at a stop
point, waiting) restarts the window; an in-place turn has its own window (less than
``min_turn`` of rotation in ``window_s`` while commanded to turn at >= ``turning_rate``).

On stuck the node backs off (:func:`plan_recovery`: the distance the footprint can
reverse clear, at ``backoff_speed``; :func:`backoff_command` drives it), marks the strip
just beyond the footprint in the blocked direction on the costmap (sticky cells: the
obstacle may be invisible to the LiDAR, e.g. below or above its scan plane) and replans;
after ``max_recoveries`` tries the goal fails with reason ``stuck``.

Units: m, rad, s; poses in map.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace
from typing import Optional, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D, wrap_angle

from .costmap import Costmap
from .footprint import base_clear_mask, region_clear, turn_sweep_clear

STUCK_REASON = "stuck"  # /navigate/status reason after the last recovery failed
BACKOFF_CHECK_STEP = 0.025  # m between footprint checks along a back-off
BACKOFF_CLEARANCE = 0.02  # m kept between the backing footprint and what is behind it


class Stuck(enum.Enum):
    DRIVING = "driving"  # commanded to drive, not moving
    TURNING = "turning"  # commanded to turn on the spot, not turning


@dataclass(frozen=True)
class ProgressConfig:
    window_s: float = 2.0  # s of being commanded to move without progress: stuck
    min_progress: float = 0.10  # m of travel that counts as progress
    moving_speed: float = 0.05  # m/s, a command at least this fast is "commanded to drive"
    min_turn: float = 0.20  # rad of rotation that counts as progress turning on the spot
    turning_rate: float = 0.20  # rad/s, an in-place command at least this fast is "commanded to turn"
    backoff_distance: float = 0.30  # m reversed away from what blocked the base
    backoff_speed: float = 0.15  # m/s
    mark_depth: float = 0.15  # m, depth of the strip marked blocked beyond the footprint
    max_recoveries: int = 3  # recoveries before the goal fails as stuck
    # before a turn on the spot: the swept footprint (rectangle and wheel discs) must stay
    # this clear, else the base first drives straight to where it is
    turn_clear_margin: float = 0.02  # m (staging points keep turn_margin, 6 cm: a base stopped 1 cm off is not moved)
    turn_clear_max_shift: float = 0.5  # m, farthest such a drive (forward or back)
    turn_clear_step: float = 0.025  # m between the places tried
    turn_clear_speed: float = 0.15  # m/s
    turn_clear_max: int = 3  # such drives per goal; then the base turns where it is


@dataclass(frozen=True)
class ProgressState:
    anchor: Optional[Tuple[float, float, float]] = None  # pose (x m, y m, yaw rad) at the last progress
    driving_s: float = 0.0  # s commanded to drive since the anchor
    turning_s: float = 0.0  # s commanded to turn on the spot since the anchor
    last_t: Optional[float] = None  # s


def progress_step(cfg: ProgressConfig, state: ProgressState, t: float, pose: Pose2D,
                  v_cmd: float, omega_cmd: float) -> Tuple[Optional[Stuck], ProgressState]:
    """One observation at sim time ``t`` (s): the base at ``pose``, last commanded
    (``v_cmd`` m/s, ``omega_cmd`` rad/s). Returns (why stuck or None, the next state)."""
    if state.anchor is None or state.last_t is None or t < state.last_t or not pose.is_finite():
        return None, ProgressState((pose.x, pose.y, pose.yaw), 0.0, 0.0, t)
    dt = t - state.last_t
    ax, ay, ayaw = state.anchor
    moved = math.hypot(pose.x - ax, pose.y - ay) >= cfg.min_progress
    turned = abs(wrap_angle(pose.yaw - ayaw)) >= cfg.min_turn
    if moved or turned:
        return None, ProgressState((pose.x, pose.y, pose.yaw), 0.0, 0.0, t)
    driving = abs(v_cmd) >= cfg.moving_speed
    turning = not driving and abs(omega_cmd) >= cfg.turning_rate
    if not driving and not turning:  # a stop restarts both windows
        return None, replace(state, driving_s=0.0, turning_s=0.0, last_t=t)
    nxt = replace(state, driving_s=state.driving_s + dt if driving else state.driving_s,
                  turning_s=state.turning_s + dt if turning else state.turning_s, last_t=t)
    if nxt.driving_s >= cfg.window_s:
        return Stuck.DRIVING, nxt
    if nxt.turning_s >= cfg.window_s:
        return Stuck.TURNING, nxt
    return None, nxt


class ProgressMonitor:
    """Holds the :class:`ProgressState` between observations."""

    def __init__(self, cfg: Optional[ProgressConfig] = None) -> None:
        self.cfg = cfg or ProgressConfig()
        self.state = ProgressState()

    def reset(self) -> None:
        self.state = ProgressState()

    def update(self, t: float, pose: Pose2D, v_cmd: float, omega_cmd: float) -> Optional[Stuck]:
        stuck, self.state = progress_step(self.cfg, self.state, t, pose, v_cmd, omega_cmd)
        return stuck


@dataclass(frozen=True)
class Recovery:
    """Back off ``distance`` m at ``speed`` m/s (negative: backwards) from ``start``,
    after marking ``blocked_points`` (K, 2) (m, map) blocked on the costmap."""
    start: Pose2D
    distance: float  # m, >= 0 (0: no room to back off; replan from here)
    speed: float  # m/s, signed
    blocked_points: np.ndarray


def blocked_strip(costmap: Costmap, pose: Pose2D, forward: bool, depth: float) -> np.ndarray:
    """(K, 2) map points of the strip ``depth`` m deep just beyond the footprint's front
    (``forward``) or rear, as wide as the footprint, one every half cell."""
    fp = costmap.cfg.footprint
    step = costmap.resolution / 2.0
    near = fp.front if forward else -fp.rear
    far = near + (depth if forward else -depth)
    xs = np.arange(min(near, far), max(near, far) + 1e-9, step)
    ys = np.arange(-fp.half_width, fp.half_width + 1e-9, step)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return pose.apply_points(np.column_stack([gx.ravel(), gy.ravel()]))


def plan_recovery(cfg: ProgressConfig, costmap: Costmap, pose: Pose2D, forward: bool) -> Recovery:
    """How to get unstuck at ``pose``: ``forward`` is the direction the base was driving
    (turning on the spot: forward). Backs off the other way as far as the area the
    footprint sweeps behind it (the base may touch what stopped it) stays clear, up to
    ``backoff_distance``; the strip beyond the blocked end is marked."""
    fp = costmap.cfg.footprint
    strip = blocked_strip(costmap, pose, forward, cfg.mark_depth)
    sign = -1.0 if forward else 1.0  # back-off direction along the heading
    distance = 0.0
    n = int(math.floor(cfg.backoff_distance / BACKOFF_CHECK_STEP + 1e-9))
    for k in range(1, n + 1):
        d = k * BACKOFF_CHECK_STEP
        if forward:  # swept behind the rear face
            lo, hi = -(fp.rear + d + BACKOFF_CLEARANCE), -fp.rear + BACKOFF_CHECK_STEP
        else:  # swept ahead of the front face
            lo, hi = fp.front - BACKOFF_CHECK_STEP, fp.front + d + BACKOFF_CLEARANCE
        if not region_clear(costmap, pose, lo, hi, fp.half_width + BACKOFF_CLEARANCE):
            break
        distance = d
    return Recovery(pose, distance, sign * cfg.backoff_speed, strip)


def backoff_command(recovery: Recovery, pose: Pose2D) -> Tuple[float, float, bool]:
    """(v m/s, omega rad/s, done) driving a back-off straight along the start heading."""
    c, s = math.cos(recovery.start.yaw), math.sin(recovery.start.yaw)
    along = (pose.x - recovery.start.x) * c + (pose.y - recovery.start.y) * s
    travelled = along * math.copysign(1.0, recovery.speed) if recovery.speed else 0.0
    if travelled >= recovery.distance or recovery.speed == 0.0:
        return 0.0, 0.0, True
    return recovery.speed, 0.0, False


def turn_blocked(cfg: ProgressConfig, costmap: Costmap, pose: Pose2D, turn_to: float, icr_offset: float) -> bool:
    """True when the base, clear at ``pose`` by ``turn_clear_margin``, would come closer
    than that to something turning on the spot to ``turn_to`` about its turning point
    (``icr_offset`` ahead). A base that is not clear where it stands is not judged (it
    is beside the table at a goal, say: its small final turns are the approach's)."""
    m = cfg.turn_clear_margin
    here = np.array([[pose.x, pose.y, pose.yaw]])
    if not base_clear_mask(costmap, here, m)[0]:
        return False
    return not turn_sweep_clear(costmap, pose, turn_to, icr_offset, m)


def plan_turn_clearance(cfg: ProgressConfig, costmap: Costmap, pose: Pose2D, turn_to: float,
                        icr_offset: float) -> Optional[float]:
    """The shortest straight drive along the heading (m, signed: negative is backwards,
    at most ``turn_clear_max_shift``) after which the turn from ``pose`` to ``turn_to``
    is clear (:func:`turn_blocked` false), the footprint and wheels ``turn_clear_margin``
    clear on the way; None if there is none."""
    m = cfg.turn_clear_margin
    n = int(math.floor(cfg.turn_clear_max_shift / cfg.turn_clear_step + 1e-9))
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    offsets = cfg.turn_clear_step * np.arange(1, n + 1)
    best: Optional[float] = None
    for sign in (-1.0, 1.0):
        line = np.column_stack([pose.x + sign * offsets * c, pose.y + sign * offsets * s,
                                np.full(n, pose.yaw)])
        ok = base_clear_mask(costmap, line, m)
        for k in range(n):
            if not ok[k] or (best is not None and offsets[k] >= abs(best)):
                break
            q = Pose2D(float(line[k, 0]), float(line[k, 1]), pose.yaw)
            if turn_sweep_clear(costmap, q, turn_to, icr_offset, m):
                best = sign * float(offsets[k])
                break
    return best
