"""Differential-drive kinematics of the four-wheel base (left = FL+BL, right = FR+BR)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Tuple


@dataclass(frozen=True)
class DiffDrive:
    wheel_radius: float  # m
    track: float  # m, effective distance between left and right wheel contact lines
    max_wheel_rate: float  # rad/s

    def wheel_rates(self, v: float, omega: float) -> Tuple[float, float]:
        """Left and right wheel rates (rad/s) for body v (m/s) and omega (rad/s).

        When a wheel would exceed its limit both are scaled by the same factor, so the
        path's curvature is kept and only the speed drops.
        """
        left = (v - omega * self.track / 2.0) / self.wheel_radius
        right = (v + omega * self.track / 2.0) / self.wheel_radius
        peak = max(abs(left), abs(right))
        if peak > self.max_wheel_rate:
            scale = self.max_wheel_rate / peak
            left, right = left * scale, right * scale
        return left, right

    @property
    def max_speed(self) -> float:
        """Fastest forward speed (m/s): both wheels at their limit."""
        return self.max_wheel_rate * self.wheel_radius

    @property
    def max_turn_rate(self) -> float:
        """Fastest turn on the spot (rad/s): the wheels at their limit, opposite ways."""
        return 2.0 * self.max_speed / self.track

    def body_velocity(self, left: float, right: float) -> Tuple[float, float]:
        """Inverse of :meth:`wheel_rates` (without limiting): (v, omega)."""
        v = self.wheel_radius * (left + right) / 2.0
        omega = self.wheel_radius * (right - left) / self.track
        return v, omega
