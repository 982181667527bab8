"""Lockstep bookkeeping (pure): which participants have finished with which instant.

The bridge opens an instant after publishing its sensors and /clock for it, records each
``/lockstep/ack`` (stamp, node name), and steps on only when :meth:`AckBarrier.complete`.
An ack with stamp T means "done with every instant up to T": a consumer that needs no
waiting for (a recorder) may ack a little ahead of the clock, and the leader only waits
for it once the clock has caught up with its ack.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, FrozenSet, Iterable, Set


@dataclass
class AckBarrier:
    participants: FrozenSet[str]
    stamp_ns: int = -1
    acked_until: Dict[str, int] = field(default_factory=dict)  # name -> latest ack stamp

    @classmethod
    def of(cls, names: Iterable[str]) -> "AckBarrier":
        return cls(frozenset(n for n in names if n))

    def open(self, stamp_ns: int) -> None:
        """Open an instant; a stamp before the previous one (a world reset) forgets acks."""
        if stamp_ns < self.stamp_ns:
            self.acked_until = {}
        self.stamp_ns = stamp_ns

    def ack(self, name: str, stamp_ns: int) -> bool:
        """Record an ack; True if it counted (known participant, covers the open instant)."""
        if name not in self.participants:
            return False
        self.acked_until[name] = max(stamp_ns, self.acked_until.get(name, -1))
        return stamp_ns >= self.stamp_ns

    @property
    def complete(self) -> bool:
        return not self.missing()

    def missing(self) -> Set[str]:
        return {n for n in self.participants if self.acked_until.get(n, -1) < self.stamp_ns}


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
