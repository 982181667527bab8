"""Lockstep bookkeeping (pure): which participant has finished with which instant.

The leader (sim bridge, bag player) opens an instant after publishing its data and
/clock for it, records each ``/lockstep/ack`` (stamp, node name), and steps on only when
:meth:`AckBarrier.complete`. An ack with stamp T means "done with every instant up to
T": a consumer that needs no waiting for (a recorder) may ack a little ahead of the
clock (:class:`AckAhead`), and the leader only waits for it once the clock has caught
up with its ack.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, FrozenSet, Iterable, Optional, Set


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


class AckAhead:
    """When a consuming-only participant acks, and up to which stamp.

    Each instant ``ns`` may be acked as "done up to ``ns + lead_ns``", so the leader steps
    on while the node works, yet never more than ``lead_ns`` ahead of it. To spare the
    leader most acks, :meth:`on_instant` only asks for one when less than half of the
    previous ack's lead is left, and on an instant re-sent (the leader lost an ack) or
    earlier than the last one (a reset).
    """

    def __init__(self, lead_ns: int) -> None:
        if lead_ns <= 0:
            raise ValueError(f"ack lead must be > 0 ns, got {lead_ns}")
        self.lead_ns = lead_ns
        self.last_ns = -1
        self.acked_until = -1

    def on_instant(self, ns: int) -> Optional[int]:
        """The stamp to ack for instant ``ns``, or None to send no ack."""
        resent_or_reset = ns <= self.last_ns
        out: Optional[int] = None
        if resent_or_reset or ns + self.lead_ns // 2 > self.acked_until:
            if not (resent_or_reset and ns == self.last_ns):
                self.acked_until = ns + self.lead_ns
            out = self.acked_until
        self.last_ns = ns
        return out
