"""Lockstep bookkeeping (pure): which participants have finished with which instant.

The bridge opens an instant after publishing its sensors and /clock for it, records each
``/lockstep/ack`` (stamp, node name), and steps on only when :meth:`AckBarrier.complete`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import FrozenSet, Iterable, Set


@dataclass
class AckBarrier:
    participants: FrozenSet[str]
    stamp_ns: int = -1
    acked: Set[str] = field(default_factory=set)

    @classmethod
    def of(cls, names: Iterable[str]) -> "AckBarrier":
        return cls(frozenset(n for n in names if n))

    def open(self, stamp_ns: int) -> None:
        self.stamp_ns = stamp_ns
        self.acked = set()

    def ack(self, name: str, stamp_ns: int) -> bool:
        """Record an ack; True if it counted (known participant, current instant)."""
        if name in self.participants and stamp_ns == self.stamp_ns:
            self.acked.add(name)
            return True
        return False

    @property
    def complete(self) -> bool:
        return self.acked >= self.participants

    def missing(self) -> Set[str]:
        return set(self.participants - self.acked)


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
