"""Time-parameterised joint trajectories, as plain data for trajectory_msgs/JointTrajectory.

Pure numpy. A path is a polyline of joint configurations (waypoints, the first one the
start). It is timed as one synchronised trapezoid along the path: the path parameter
``u`` is measured in "seconds at full speed" (each segment lasts as long as its slowest
joint needs at ``velocity_scale`` x its velocity limit), and ``u(t)`` accelerates over
``ramp_time``, cruises at 1 and decelerates; every joint therefore stays within its
scaled limit, all joints start and stop together, and the path passes exactly through
every waypoint (their instants are points of the trajectory).

The simulator's controller interpolates linearly between points starting from its current
targets (sim_bridge ``Trajectory.sample``), so points are sampled every
``sample_period`` s; ``time_from_start`` of the first point is > 0 (the start itself is
not sent). :func:`reached` is the phase-end test on /joint_states.

Units: rad or m, s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence, Tuple

import numpy as np

TIME_EPSILON = 1e-6  # s, points closer than this are merged


@dataclass(frozen=True)
class TrajectoryConfig:
    velocity_scale: float = 0.8  # fraction of each joint's velocity limit used
    ramp_time: float = 0.4  # s, from rest to cruise speed (and back)
    sample_period: float = 0.1  # s between points
    min_duration: float = 0.2  # s, even for a move of nothing (a hold)

    def __post_init__(self) -> None:
        if not 0.0 < self.velocity_scale <= 1.0:
            raise ValueError(f"velocity_scale must be in (0, 1], got {self.velocity_scale}")
        for name in ("ramp_time", "sample_period", "min_duration"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"TrajectoryConfig.{name} must be > 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class TrajectoryPoint:
    positions: Tuple[float, ...]  # rad or m, joint_names order
    time_from_start: float  # s


@dataclass(frozen=True)
class JointTrajectory:
    """What a trajectory_msgs/JointTrajectory carries: joint names and timed points."""
    joint_names: Tuple[str, ...]
    start: Tuple[float, ...]  # positions at t = 0 (not a point: the controller starts there)
    points: Tuple[TrajectoryPoint, ...]

    @property
    def duration(self) -> float:
        return self.points[-1].time_from_start if self.points else 0.0

    @property
    def final(self) -> np.ndarray:
        return np.array(self.points[-1].positions if self.points else self.start)

    def sample(self, t: float) -> np.ndarray:
        """Positions at ``t`` s, interpolated linearly between points (as the simulator does)."""
        times = np.array([0.0] + [p.time_from_start for p in self.points])
        rows = np.array([self.start] + [p.positions for p in self.points])
        return np.array([np.interp(t, times, rows[:, j]) for j in range(rows.shape[1])])

    def peak_velocities(self) -> np.ndarray:
        """Largest |velocity| (rad/s or m/s) of each joint between consecutive points."""
        times = np.array([0.0] + [p.time_from_start for p in self.points])
        rows = np.array([self.start] + [p.positions for p in self.points])
        if len(times) < 2:
            return np.zeros(len(self.joint_names))
        return np.max(np.abs(np.diff(rows, axis=0)) / np.diff(times)[:, None], axis=0)


def _path_time(u_total: float, ramp: float) -> Tuple[float, float]:
    """(duration s, peak path speed) of a rest-to-rest trapezoid covering ``u_total``
    with unit cruise speed and acceleration 1 / ramp."""
    if u_total >= ramp:  # accelerating covers ramp / 2, decelerating the same
        return u_total + ramp, 1.0
    peak = math.sqrt(u_total / ramp)
    return 2.0 * ramp * peak, peak


def _u_of_t(t: np.ndarray, u_total: float, ramp: float) -> np.ndarray:
    """Path parameter at times ``t`` along the trapezoid."""
    T, peak = _path_time(u_total, ramp)
    t_acc = peak * ramp
    acc = 1.0 / ramp
    u = np.where(t < t_acc, 0.5 * acc * t * t,
                 np.where(t <= T - t_acc, 0.5 * acc * t_acc * t_acc + peak * (t - t_acc),
                          u_total - 0.5 * acc * (T - t) ** 2))
    return np.clip(u, 0.0, u_total)


def _t_of_u(u: float, u_total: float, ramp: float) -> float:
    """Inverse of :func:`_u_of_t` (the instant a waypoint is passed)."""
    T, peak = _path_time(u_total, ramp)
    t_acc = peak * ramp
    u_acc = 0.5 * peak * t_acc
    if u <= u_acc:
        return math.sqrt(2.0 * u * ramp)
    if u <= u_total - u_acc:
        return t_acc + (u - u_acc) / peak
    return T - math.sqrt(max(0.0, 2.0 * (u_total - u) * ramp))


def time_parameterize(waypoints: Sequence[Sequence[float]], velocity_limits: Sequence[float],
                      joint_names: Sequence[str], config: TrajectoryConfig = TrajectoryConfig()
                      ) -> JointTrajectory:
    """The timed trajectory through ``waypoints`` (K, n), the first being the start.

    ``velocity_limits`` (n,) are the URDF limits (rad/s or m/s); each joint moves at most
    ``config.velocity_scale`` times its limit.
    """
    W = np.atleast_2d(np.asarray(waypoints, dtype=float))
    v = np.asarray(velocity_limits, dtype=float) * config.velocity_scale
    if W.shape[1] != len(v) or len(joint_names) != len(v):
        raise ValueError(f"{W.shape[1]} positions, {len(v)} velocity limits, {len(joint_names)} names")
    if not np.all(np.isfinite(W)):
        raise ValueError("trajectory waypoints must be finite")
    if not np.all(v > 0):
        raise ValueError("velocity limits must be > 0")
    start = tuple(float(x) for x in W[0])
    tau = np.max(np.abs(np.diff(W, axis=0)) / v, axis=1) if len(W) > 1 else np.zeros(0)
    keep = np.r_[True, tau > 0.0]
    W, tau = W[keep], tau[tau > 0.0]
    u_total = float(np.sum(tau))
    if u_total <= 0.0:
        return JointTrajectory(tuple(joint_names), start,
                               (TrajectoryPoint(start, max(config.min_duration, config.sample_period)),))
    ramp = config.ramp_time
    T, _ = _path_time(u_total, ramp)
    scale = max(1.0, config.min_duration / T)  # stretch very short moves
    cum = np.r_[0.0, np.cumsum(tau)]
    n = max(1, int(math.ceil(T / config.sample_period - 1e-9)))
    times = set(np.round(np.linspace(0.0, T, n + 1)[1:], 9))
    times.update(round(_t_of_u(float(u), u_total, ramp), 9) for u in cum[1:-1])
    times = np.array(sorted(t for t in times if t > TIME_EPSILON))
    times = times[np.r_[True, np.diff(times) > TIME_EPSILON]]
    u = _u_of_t(times, u_total, ramp)
    u[-1] = u_total
    rows = np.stack([np.interp(u, cum, W[:, j]) for j in range(W.shape[1])], axis=1)
    points = tuple(TrajectoryPoint(tuple(float(x) for x in row), float(t * scale)) for row, t in zip(rows, times))
    return JointTrajectory(tuple(joint_names), start, points)


def reached(measured: Sequence[float], target: Sequence[float], tolerance) -> bool:
    """True when every joint of ``measured`` is within ``tolerance`` (scalar or per
    joint, rad or m) of ``target``; False when a value is missing or not finite."""
    m = np.asarray(measured, dtype=float)
    t = np.asarray(target, dtype=float)
    if m.shape != t.shape or not np.all(np.isfinite(m)):
        return False
    return bool(np.all(np.abs(m - t) <= np.asarray(tolerance, dtype=float)))
