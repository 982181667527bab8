"""Control instants of the bridge (pure): which physics step each instant ends on, and
which instants each sensor is published at.
"""
from __future__ import annotations


def rate_divisor(control_rate_hz: float, rate_hz: float) -> int:
    """Publish every n-th control instant for ``rate_hz``; the rate must divide the control rate."""
    if rate_hz <= 0:
        raise ValueError(f"rate {rate_hz} Hz must be positive")
    n = control_rate_hz / rate_hz
    if abs(n - round(n)) > 1e-9 or round(n) < 1:
        raise ValueError(f"rate {rate_hz} Hz does not divide the control rate {control_rate_hz} Hz")
    return int(round(n))


def control_instant_step(index: int, physics_hz: int, control_hz: int) -> int:
    """Physics step count at control instant ``index`` (ceil, exact integer arithmetic)."""
    return -((-index * physics_hz) // control_hz)
