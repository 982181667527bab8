"""Path following for the skid-steer base: (pose, velocity, path, t) -> (v, omega).

Pure Python + numpy. The follower steers the base's **turning point** P, ``icr_offset``
ahead of base_link: turning on the spot, a four-wheel skid-steer base rotates about a
point ahead of its centre (measured 0.117 m, see the localization README), so base_link
slides sideways while P stays put. P moves like an ideal unicycle point, so a turn in
place never undoes a position P has reached; each leg's end target for P is the stop
position plus ``icr_offset`` along the heading the base turns to there, so after the
turn base_link is where the path says.

Per control step (a few ms of Python):

- **track**: pure pursuit of P along the leg, lookahead ``lookahead_min + lookahead_gain
  * |v|`` (capped), the path extended straight past its end so the lookahead never
  shrinks to nothing; omega = v * curvature (pure pursuit) + PID on the heading error to
  the lookahead point less the bearing it has from the path itself (0 on a straight; on
  a curve that part is the curve, already in the pure-pursuit term) (``nav_kp/ki/kd``;
  the integral clamped and frozen while omega saturates; the derivative of the error
  over sim time, low-pass filtered). P's path is the base's path shifted ``icr_offset``
  along the heading the base has there on a curve (:func:`footprint.body_headings`), so that
  base_link, not P, stays on the planned curve. Speed: the
  least of ``max_speed``, slower near obstacles (the cost at the robot), the stopping
  profile ``sqrt(2 a d)`` to the leg's end, the curvature's lateral acceleration and
  turn-rate limits, scaled by cos(heading error); accelerations limited.
- **turn**: heading error to the lookahead point above ``turn_in_place_angle``: v = 0 and
  the PID turns the base until the error is below ``turn_resume_angle``.
- **align**: at a leg's end, v = 0 and omega = ``angle_kp`` * the heading error to the
  leg's final heading, capped so the base can stop in time (``sqrt(2 alpha e)``).
- **retreat**: aligned at the goal but off it sideways by more than ``xy_tolerance``:
  back straight up ``retreat_distance`` and drive the last leg again (at most
  ``max_retries`` times, and only where the caller says there is room behind).
- **done**: within ``xy_tolerance`` and ``yaw_tolerance`` of the goal, or out of retries
  (``Command.within_tolerance`` tells which); (0, 0).

Everything the follower remembers is in :class:`FollowerState` (returned, never hidden);
:class:`PathFollower` is a small holder of the state for a node.

Units: m, rad, s; poses in map.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace
from typing import Optional, Tuple

import numpy as np
from navgrasp_common.core.pose import Pose2D, wrap_angle

from .footprint import path_headings
from .global_planner import Path

PROJECTION_WINDOW = 40  # path segments ahead of the last progress index searched for the nearest point
MIN_DT = 1e-6  # s, a step shorter than this repeats the previous command
SETTLED_OMEGA = 0.05  # rad/s, the base counts as no longer turning below this rate
STALE_COMMAND_S = 0.5  # s, after this long without a command the bridge's watchdog has stopped the base


class Mode(enum.Enum):
    TRACK = "track"
    TURN = "turn"
    ALIGN = "align"
    RETREAT = "retreat"
    DONE = "done"


@dataclass(frozen=True)
class FollowerConfig:
    control_period: float = 0.02  # s, the command period (the step assumed for the first command)
    max_speed: float = 0.5  # m/s
    min_speed: float = 0.02  # m/s, creeping speed at the end of a leg
    final_speed: float = 0.25  # m/s, speed cap over the last final_distance m before a stop
    final_distance: float = 0.6  # m
    max_accel: float = 0.6  # m/s^2, speed change limit
    stop_decel: float = 0.4  # m/s^2, the stopping profile v <= sqrt(2 stop_decel d)
    max_omega: float = 1.2  # rad/s
    max_alpha: float = 4.0  # rad/s^2, turn-rate change limit
    max_lateral_accel: float = 0.6  # m/s^2, v <= sqrt(a / curvature)
    lookahead_min: float = 0.10  # m
    lookahead_gain: float = 0.6  # s, lookahead grows with speed
    lookahead_max: float = 0.5  # m
    nav_kp: float = 1.5  # rad/s per rad of heading error to the lookahead point
    nav_ki: float = 0.3  # rad/s per rad s
    nav_kd: float = 0.05  # rad/s per rad/s
    integral_limit: float = 0.5  # rad s, anti-windup clamp of the heading error's integral
    derivative_tau: float = 0.03  # s, low-pass time constant of the derivative
    angle_kp: float = 3.0  # rad/s per rad, final in-place turn
    turn_in_place_angle: float = 0.7  # rad, heading error above which the base turns on the spot
    turn_resume_angle: float = 0.15  # rad, ... until it is below this
    obstacle_slowdown: float = 0.6  # speed scale lost at cost 1 (1 - slowdown * cost)
    obstacle_min_speed: float = 0.15  # m/s, the slowdown never goes below this
    stop_tolerance: float = 0.003  # m, a leg ends when P is this close to its target (along the heading)
    homing_distance: float = 0.10  # m, this close to a leg's target P steers straight at it
    homing_turn_angle: float = 0.30  # rad, homing on a target, a larger bearing is turned on the spot
    heading_freeze_distance: float = 0.02  # m, closer than this the heading is held (no bearing)
    xy_tolerance: float = 0.015  # m, goal reached within this distance ...
    yaw_tolerance: float = 0.0175  # rad, ... and this heading error (1 deg)
    align_tolerance: float = 0.005  # rad, the final turn aims this close
    icr_offset: float = 0.117  # m, the base turns on the spot about a point this far ahead
    retreat_distance: float = 0.30  # m backed up along the goal heading before a retry
    retreat_speed: float = 0.15  # m/s
    retreat_margin: float = 0.10  # m, footprint clearance a retreat needs behind the base
    max_retries: int = 2  # retreats before the follower reports done with the error left


@dataclass(frozen=True)
class Leg:
    """One stop-to-stop piece of a path, for the turning point P."""
    points: np.ndarray  # (M, 2) P's polyline (m), ending at ``target``
    s: np.ndarray  # (M,) cumulative length (m)
    target: np.ndarray  # (2,) where P must end: stop xy + icr_offset * heading(final_yaw)
    base_end: np.ndarray  # (2,) base_link at the end (the path's stop point)
    final_yaw: float  # rad, heading the base turns to at the end
    direction: np.ndarray  # (2,) unit direction of the last segment (the extension past the end)
    first_index: int  # path index of the leg's first pose


@dataclass(frozen=True)
class Track:
    """A path cut into legs at its stops, precomputed for the follower."""
    legs: Tuple[Leg, ...]
    goal: Pose2D

    @classmethod
    def of(cls, path: Path, icr_offset: float) -> "Track":
        poses = np.asarray(path.poses, dtype=float)
        legs = []
        first = 0
        headings = path_headings(poses, path.stops, icr_offset)
        for stop in path.stops:
            seg = poses[first:stop + 1]
            yaw_end = float(path.goal.yaw) if stop == len(poses) - 1 else float(poses[stop, 2])
            psi = headings[first:stop + 1]
            pts = seg[:, :2] + icr_offset * np.column_stack([np.cos(psi), np.sin(psi)])
            target = poses[stop, :2] + icr_offset * np.array([math.cos(yaw_end), math.sin(yaw_end)])
            pts[-1] = target
            if len(pts) == 1:
                pts = np.vstack([seg[:1, :2], target])
            d = np.diff(pts, axis=0)
            lengths = np.hypot(d[:, 0], d[:, 1])
            keep = np.concatenate([[True], lengths > 1e-9])
            pts = pts[keep]
            if len(pts) == 1:  # no length at all: a turn on the spot
                pts = np.vstack([pts, pts])
            d = np.diff(pts, axis=0)
            lengths = np.hypot(d[:, 0], d[:, 1])
            s = np.concatenate([[0.0], np.cumsum(lengths)])
            last = d[-1] / lengths[-1] if lengths[-1] > 1e-9 else np.array([math.cos(yaw_end), math.sin(yaw_end)])
            legs.append(Leg(pts, s, target, poses[stop, :2].copy(), yaw_end, last, first))
            first = stop
        return cls(tuple(legs), path.goal)


@dataclass(frozen=True)
class FollowerState:
    leg: int = 0
    index: int = 0  # segment of the leg P was last nearest to
    mode: Mode = Mode.TRACK
    integral: float = 0.0  # rad s
    prev_error: Optional[float] = None  # rad
    derivative: float = 0.0  # rad/s, filtered
    prev_t: Optional[float] = None  # s
    v: float = 0.0  # m/s, last command
    omega: float = 0.0  # rad/s, last command
    retries: int = 0
    retreat_from: Optional[Tuple[float, float]] = None  # P where a retreat began (m)


@dataclass(frozen=True)
class Command:
    v: float  # m/s
    omega: float  # rad/s
    mode: Mode
    distance: float  # m, base_link to the goal
    heading_error: float  # rad, goal yaw - yaw
    within_tolerance: bool = False  # distance and heading error within the goal tolerances
    turn_to: Optional[float] = None  # rad, turning on the spot (TURN, ALIGN): the heading it turns to

    @property
    def done(self) -> bool:
        """The follower has finished: reached (``within_tolerance``), or out of retries."""
        return self.mode is Mode.DONE


def _project(leg: Leg, p: np.ndarray, start: int) -> Tuple[int, float]:
    """Nearest point of the leg to p, searched from segment ``start``: (segment, s (m))."""
    n = len(leg.points) - 1
    lo, hi = min(start, n - 1), min(start + PROJECTION_WINDOW, n)
    a, b = leg.points[lo:hi], leg.points[lo + 1:hi + 1]
    ab = b - a
    l2 = np.maximum((ab * ab).sum(axis=1), 1e-12)
    u = np.clip(((p - a) * ab).sum(axis=1) / l2, 0.0, 1.0)
    q = a + u[:, None] * ab
    k = int(np.argmin(((q - p) ** 2).sum(axis=1)))
    seg = lo + k
    return seg, float(leg.s[seg] + u[k] * math.sqrt(l2[k]))


def _point_at(leg: Leg, s: float) -> np.ndarray:
    """Point of the leg (extended straight past its end) at arc length s (m)."""
    if s >= leg.s[-1]:
        return leg.target + (s - leg.s[-1]) * leg.direction
    j = int(np.searchsorted(leg.s, s, side="right")) - 1
    j = min(max(j, 0), len(leg.s) - 2)
    span = leg.s[j + 1] - leg.s[j]
    u = 0.0 if span <= 1e-12 else (s - leg.s[j]) / span
    return leg.points[j] + u * (leg.points[j + 1] - leg.points[j])


def _limit(value: float, previous: float, rate: float, dt: float) -> float:
    return min(max(value, previous - rate * dt), previous + rate * dt)


def _clip(x: float, bound: float) -> float:
    return min(max(x, -bound), bound)


def follow(cfg: FollowerConfig, track: Track, state: FollowerState, pose: Pose2D, t: float,
           velocity: Optional[Tuple[float, float]] = None, cost: float = 0.0,
           can_retreat: bool = True) -> Tuple[Command, FollowerState]:
    """One control step at sim time ``t`` (s): the command and the next state.

    ``pose``: base_link in map; ``velocity``: (v m/s, omega rad/s) estimate, or None (the
    last command is used); ``cost``: the costmap's cost in [0, 1] at the base;
    ``can_retreat``: there is room to back up ``retreat_distance`` (False: no retry, done
    with the error left).
    """
    goal = track.goal
    dist_goal = math.hypot(goal.x - pose.x, goal.y - pose.y)
    yaw_err_goal = wrap_angle(goal.yaw - pose.yaw)
    within = dist_goal <= cfg.xy_tolerance and abs(yaw_err_goal) <= cfg.yaw_tolerance

    def out(v: float, w: float, mode: Mode, turn_to: Optional[float] = None,
            **changes) -> Tuple[Command, FollowerState]:
        nxt = replace(state, mode=mode, v=v, omega=w, prev_t=t, **changes)
        return Command(v, w, mode, dist_goal, yaw_err_goal, within, turn_to), nxt

    if state.mode is Mode.DONE or not pose.is_finite():
        return out(0.0, 0.0, state.mode)
    if state.prev_t is None:
        dt = cfg.control_period
    else:
        dt = t - state.prev_t
        if abs(dt) < MIN_DT:  # the same instant again: the same command
            return Command(state.v, state.omega, state.mode, dist_goal, yaw_err_goal, within), state
        if dt > STALE_COMMAND_S or dt < 0.0:  # silent for long (or time went back): the base stopped
            dt = cfg.control_period
            state = replace(state, v=0.0, omega=0.0, integral=0.0, prev_error=None, derivative=0.0)
    v_now, w_now = velocity if velocity is not None else (state.v, state.omega)
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    p = np.array([pose.x + cfg.icr_offset * c, pose.y + cfg.icr_offset * s])
    leg = track.legs[min(state.leg, len(track.legs) - 1)]
    last_leg = state.leg >= len(track.legs) - 1

    if state.mode is Mode.ALIGN:
        err = wrap_angle(leg.final_yaw - pose.yaw)
        settled = abs(w_now) < SETTLED_OMEGA and state.v == 0.0  # stopped driving, not turning
        if abs(err) <= cfg.align_tolerance and settled:
            if not last_leg:
                return out(0.0, _limit(0.0, state.omega, cfg.max_alpha, dt), Mode.TRACK, leg=state.leg + 1,
                           index=0, integral=0.0, prev_error=None, derivative=0.0)
            w = _limit(0.0, state.omega, cfg.max_alpha, dt)
            if dist_goal <= cfg.xy_tolerance or state.retries >= cfg.max_retries or not can_retreat:
                return out(0.0, w, Mode.DONE if w == 0.0 else Mode.ALIGN)
            return out(0.0, w, Mode.RETREAT, retries=state.retries + 1,
                       retreat_from=(float(p[0]), float(p[1])))
        # angular speed from which the turn can still stop within the error left
        w_cap = math.sqrt(max(cfg.max_alpha * abs(err), 0.0))
        w_des = math.copysign(min(cfg.angle_kp * abs(err), w_cap, cfg.max_omega), err)
        w = _limit(w_des, state.omega, cfg.max_alpha, dt)
        v = _limit(0.0, state.v, cfg.max_accel, dt)
        return out(v, w, Mode.ALIGN, leg.final_yaw)

    if state.mode is Mode.RETREAT:
        start = np.asarray(state.retreat_from)
        # along the heading it backs up on (the goal's): the leg's last segment may point
        # sideways (a start a few cm beside the goal gives a direct leg of that length)
        backward = np.array([math.cos(leg.final_yaw), math.sin(leg.final_yaw)])
        backed = float(np.dot(start - p, backward))
        if backed >= cfg.retreat_distance:
            seg, _ = _project(leg, p, 0)
            return out(_limit(0.0, state.v, cfg.max_accel, dt), 0.0, Mode.TRACK, index=seg,
                       integral=0.0, prev_error=None, derivative=0.0)
        err = wrap_angle(leg.final_yaw - pose.yaw)
        w = _limit(_clip(cfg.angle_kp * err, cfg.max_omega), state.omega, cfg.max_alpha, dt)
        remaining = cfg.retreat_distance - backed
        v_des = -min(cfg.retreat_speed, math.sqrt(2.0 * cfg.stop_decel * remaining) + cfg.min_speed)
        return out(_limit(v_des, state.v, cfg.max_accel, dt), w, Mode.RETREAT)

    # TRACK or TURN: pure pursuit of P with the heading PID
    seg, s_here = _project(leg, p, state.index)
    lookahead = min(max(cfg.lookahead_min + cfg.lookahead_gain * abs(v_now), cfg.lookahead_min),
                    cfg.lookahead_max)
    to_target = leg.target - p
    d_target = float(math.hypot(to_target[0], to_target[1]))
    homing = s_here + lookahead >= leg.s[-1] or d_target <= cfg.homing_distance
    alpha_path = 0.0
    if homing:  # the lookahead reaches the end: steer P straight at the leg's target
        ahead = float(to_target[0] * c + to_target[1] * s)  # m, target ahead of P along the heading
        if d_target < cfg.heading_freeze_distance:  # too close for a bearing: hold the heading
            alpha, dist_aim, to_end = 0.0, max(d_target, 1e-6), ahead
            arrived = ahead <= cfg.stop_tolerance
        else:
            alpha = wrap_angle(math.atan2(float(to_target[1]), float(to_target[0])) - pose.yaw)
            dist_aim, to_end = d_target, d_target
            arrived = d_target <= cfg.stop_tolerance
    else:
        aim = _point_at(leg, s_here + lookahead)
        dx, dy = float(aim[0] - p[0]), float(aim[1] - p[1])
        alpha = wrap_angle(math.atan2(dy, dx) - pose.yaw)
        # the bearing the lookahead point has from the path itself (0 on a straight): on a
        # curve that much of alpha is the curve, not an error for the PID
        here = _point_at(leg, s_here)
        tangent = leg.points[seg + 1] - leg.points[seg]
        alpha_path = wrap_angle(math.atan2(float(aim[1] - here[1]), float(aim[0] - here[0]))
                                - math.atan2(float(tangent[1]), float(tangent[0])))
        dist_aim = max(math.hypot(dx, dy), 1e-6)
        to_end = float(leg.s[-1] - s_here)
        arrived = False
    if arrived:
        v = _limit(0.0, state.v, cfg.max_accel, dt)
        w = _limit(0.0, state.omega, cfg.max_alpha, dt)
        return out(v, w, Mode.ALIGN, leg.final_yaw, index=seg, integral=0.0, prev_error=None, derivative=0.0)

    mode = state.mode
    turn_above = cfg.homing_turn_angle if homing else cfg.turn_in_place_angle
    if mode is Mode.TRACK and abs(alpha) > turn_above:
        mode = Mode.TURN
    elif mode is Mode.TURN and abs(alpha) < cfg.turn_resume_angle:
        mode = Mode.TRACK

    # heading PID on alpha, less the path's own bearing while tracking (sim-time
    # derivative, low-pass; clamped, conditional integral)
    error = alpha if mode is Mode.TURN else wrap_angle(alpha - alpha_path)
    if state.prev_error is None:
        deriv = 0.0
    else:
        raw = wrap_angle(error - state.prev_error) / dt
        k = dt / (cfg.derivative_tau + dt)
        deriv = state.derivative + k * (raw - state.derivative)
    curvature = 2.0 * math.sin(alpha) / dist_aim

    if mode is Mode.TURN:
        v_des = 0.0
    else:
        v_des = cfg.max_speed
        slow = max(cfg.max_speed * (1.0 - cfg.obstacle_slowdown * min(max(cost, 0.0), 1.0)),
                   cfg.obstacle_min_speed)
        v_des = min(v_des, slow)
        if to_end < cfg.final_distance:
            v_des = min(v_des, cfg.final_speed)
        v_des = min(v_des, max(math.sqrt(2.0 * cfg.stop_decel * max(to_end, 0.0)), cfg.min_speed))
        if abs(curvature) > 1e-9:
            v_des = min(v_des, math.sqrt(cfg.max_lateral_accel / abs(curvature)),
                        cfg.max_omega / abs(curvature))
        v_des *= max(math.cos(alpha), 0.0)
    v = _limit(v_des, state.v, cfg.max_accel, dt)

    integral = state.integral
    pid = cfg.nav_kp * error + cfg.nav_ki * integral + cfg.nav_kd * deriv
    w_des = v * curvature + pid
    saturated = abs(w_des) >= cfg.max_omega and (w_des * error) > 0.0
    if not saturated:  # anti-windup: integrate only while the output has room
        integral = _clip(integral + error * dt, cfg.integral_limit)
    w = _limit(_clip(w_des, cfg.max_omega), state.omega, cfg.max_alpha, dt)
    return out(v, w, mode, wrap_angle(pose.yaw + alpha) if mode is Mode.TURN else None,
               index=seg, integral=integral, prev_error=error, derivative=deriv)


class PathFollower:
    """Holds a :class:`Track` and the :class:`FollowerState` between control steps."""

    def __init__(self, cfg: Optional[FollowerConfig] = None) -> None:
        self.cfg = cfg or FollowerConfig()
        self.track: Optional[Track] = None
        self.state = FollowerState()

    def set_path(self, path: Path) -> None:
        """Follow ``path`` from now on (a replan keeps the last command for the limits)."""
        self.track = Track.of(path, self.cfg.icr_offset)
        self.state = FollowerState(v=self.state.v, omega=self.state.omega, prev_t=self.state.prev_t)

    def clear(self) -> None:
        self.track = None
        self.state = FollowerState()

    def step(self, pose: Pose2D, t: float, velocity: Optional[Tuple[float, float]] = None,
             cost: float = 0.0, can_retreat: bool = True) -> Command:
        """The command for sim time ``t``; (0, 0) without a path."""
        if self.track is None:
            return Command(0.0, 0.0, Mode.DONE, 0.0, 0.0)
        cmd, self.state = follow(self.cfg, self.track, self.state, pose, t, velocity, cost, can_retreat)
        return cmd


def predict_pose(pose: Pose2D, v: float, omega: float, dt: float, icr_offset: float = 0.0) -> Pose2D:
    """``pose`` moved for ``dt`` s at the body speeds (v m/s, omega rad/s), turning about
    the point ``icr_offset`` m ahead (base_link slides sideways at -icr_offset * omega):
    a pose estimate carried forward to the instant a command will act (the pose arrives
    with each scan, and a command acts a few control steps after it is computed)."""
    if dt <= 0.0:
        return pose
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    px, py = pose.x + icr_offset * c, pose.y + icr_offset * s  # the turning point moves like a unicycle
    yaw = pose.yaw + omega * dt
    if abs(omega * dt) < 1e-9:
        mid = pose.yaw + 0.5 * omega * dt
        px, py = px + v * dt * math.cos(mid), py + v * dt * math.sin(mid)
    else:
        r = v / omega
        px += r * (math.sin(yaw) - math.sin(pose.yaw))
        py -= r * (math.cos(yaw) - math.cos(pose.yaw))
    return Pose2D(px - icr_offset * math.cos(yaw), py - icr_offset * math.sin(yaw), wrap_angle(yaw))
