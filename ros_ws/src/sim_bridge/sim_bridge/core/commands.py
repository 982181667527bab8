"""Validation and interpolation of actuator commands (pure; messages are converted outside).

Bad input never reaches the physics: each parser raises :class:`CommandError` with a
one-line reason, and the caller logs it and keeps the previous command.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Dict, Mapping, Sequence, Tuple

from .robot_model import JointLimit


class CommandError(ValueError):
    """A command that was rejected; the message says why."""


def check_twist(v: float, omega: float, max_speed: float, max_turn_rate: float) -> Tuple[float, float, str]:
    """(v, omega, note): a body velocity (m/s, rad/s) within the base's physical limits.
    Non-finite values are refused (:class:`CommandError`); a command beyond ``max_speed``
    or ``max_turn_rate`` is scaled down, both components by the same factor (the path's
    curvature is kept, and no later product can overflow), and ``note`` says so (empty
    when the command was within the limits)."""
    if not (math.isfinite(v) and math.isfinite(omega)):
        raise CommandError(f"cmd_vel has non-finite values (linear.x={v}, angular.z={omega})")
    scale = min(1.0, max_speed / abs(v) if v else 1.0, max_turn_rate / abs(omega) if omega else 1.0)
    if scale >= 1.0:
        return v, omega, ""
    note = (f"cmd_vel (linear.x={v:.4g} m/s, angular.z={omega:.4g} rad/s) beyond the base's limits "
            f"({max_speed:.3g} m/s, {max_turn_rate:.3g} rad/s): scaled by {scale:.3g}")
    return v * scale, omega * scale, note


def check_opening(opening: float, opening_range: Tuple[float, float]) -> float:
    lo, hi = opening_range
    if not math.isfinite(opening):
        raise CommandError(f"gripper opening is not finite ({opening})")
    if not lo - 1e-9 <= opening <= hi + 1e-9:
        raise CommandError(f"gripper opening {opening:.4f} m outside [{lo:.3f}, {hi:.3f}] m")
    return opening


@dataclass(frozen=True)
class Trajectory:
    """Joint-space trajectory, linearly interpolated between waypoints."""

    joint_names: Tuple[str, ...]
    times: Tuple[float, ...]  # s from the trajectory's start, strictly increasing, times[0] > 0 ok
    positions: Tuple[Tuple[float, ...], ...]  # one row per time

    def sample(self, t: float, start: Mapping[str, float]) -> Dict[str, float]:
        """Joint targets at ``t`` s after the start; ``start`` holds positions at t = 0."""
        first = tuple(start[n] for n in self.joint_names)
        times = (0.0,) + self.times
        rows = (first,) + self.positions
        if t >= times[-1]:
            return dict(zip(self.joint_names, rows[-1]))
        k = max(bisect.bisect_right(times, t), 1)
        t0, t1 = times[k - 1], times[k]
        a = 0.0 if t1 <= t0 else (t - t0) / (t1 - t0)
        return {n: p0 + a * (p1 - p0) for n, p0, p1 in zip(self.joint_names, rows[k - 1], rows[k])}

    @property
    def duration(self) -> float:
        return self.times[-1]


def parse_trajectory(joint_names: Sequence[str], points: Sequence[Tuple[Sequence[float], float]],
                     limits: Mapping[str, JointLimit]) -> Trajectory:
    """Check names, lengths, finiteness, limits and timing; return the trajectory.

    ``points`` is a sequence of (positions, time_from_start_s).
    """
    names = tuple(joint_names)
    if not names:
        raise CommandError("trajectory has no joint names")
    unknown = [n for n in names if n not in limits]
    if unknown:
        raise CommandError(f"trajectory names unknown joints {unknown}; allowed: {sorted(limits)}")
    if len(set(names)) != len(names):
        raise CommandError(f"trajectory repeats joint names {list(names)}")
    if not points:
        raise CommandError("trajectory has no points")
    times, rows = [], []
    for i, (positions, t) in enumerate(points):
        if len(positions) != len(names):
            raise CommandError(f"point {i} has {len(positions)} positions for {len(names)} joints")
        if not math.isfinite(t) or t < 0:
            raise CommandError(f"point {i} has invalid time_from_start {t}")
        if times and t <= times[-1]:
            raise CommandError(f"point {i} time_from_start {t} s is not after {times[-1]} s")
        for name, q in zip(names, positions):
            lim = limits[name]
            if not math.isfinite(q):
                raise CommandError(f"point {i} joint {name} is not finite ({q})")
            if not lim.lower - 1e-9 <= q <= lim.upper + 1e-9:
                raise CommandError(f"point {i} joint {name} = {q:.4f} outside "
                                   f"[{lim.lower:.3f}, {lim.upper:.3f}]")
        times.append(float(t))
        rows.append(tuple(float(q) for q in positions))
    return Trajectory(names, tuple(times), tuple(rows))


@dataclass
class _Scheduled:
    due_ns: int
    seq: int  # arrival order among commands due at the same instant
    kind: str
    value: object


class CommandSchedule:
    """Commands held until their control instant: the fixed actuation latency.

    A command computed for instant s (its stamp) is applied at the first control instant
    at or after s + ``latency_ns`` (instants need not be evenly spaced). The leader steps
    on from instant t only when every commanding participant is done up to t - latency,
    so a command is always in by the time it is due; one that arrives after its instant
    was stepped from (a node that commands but was not declared an actor) is applied at
    the next step and counted in ``late``. A stamp of 0 means "as soon as possible" (a
    user's command line), never late.
    """

    def __init__(self, latency_ns: int) -> None:
        if latency_ns < 0:
            raise ValueError(f"actuation latency must be >= 0 ns, got {latency_ns}")
        self.latency_ns = latency_ns
        self._queue: list = []
        self._seq = 0
        self._popped_ns = -1  # the last instant whose due commands were applied
        self.late = 0

    def push(self, kind: str, value: object, stamp_ns: int) -> bool:
        """Hold ``value`` (a command of ``kind``) computed for ``stamp_ns``; True if it is
        late (the instant it was due at has been stepped from)."""
        due = -1 if stamp_ns <= 0 else stamp_ns + self.latency_ns
        late = stamp_ns > 0 and due <= self._popped_ns
        if late:
            self.late += 1
        self._seq += 1
        self._queue.append(_Scheduled(due, self._seq, kind, value))
        return late

    def pop_due(self, now_ns: int) -> list:
        """(kind, value) of every command due at instant ``now_ns`` (or earlier), in (due,
        arrival) order: the last of a kind is the one that stays in force."""
        due = sorted((c for c in self._queue if c.due_ns <= now_ns), key=lambda c: (c.due_ns, c.seq))
        self._queue = [c for c in self._queue if c.due_ns > now_ns]
        self._popped_ns = max(self._popped_ns, now_ns)
        return [(c.kind, c.value) for c in due]

    def clear(self) -> None:
        """Forget every held command (a world reset)."""
        self._queue = []
        self._popped_ns = -1

    def __len__(self) -> int:
        return len(self._queue)
