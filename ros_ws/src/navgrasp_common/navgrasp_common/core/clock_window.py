"""Input stamps judged against the latest /clock (pure; the node edge is
:class:`navgrasp_common.clock_guard.ClockGuard`).

A message stamped far from the current sim time (one stray stamp 90 s in the past or
1000 s in the future) is dropped, not taken for time going back: only /clock itself going
back (a bag loop, a world reset) means that, and the caller resets its state then.
"""
from __future__ import annotations

from typing import Optional

NS_PER_S = 1_000_000_000


class ClockWindow:
    """``max_offset_s`` (s, > 0; 0 turns the check off): how far from the latest /clock an
    input's stamp may be. Before the first /clock every stamp is taken."""

    def __init__(self, max_offset_s: float) -> None:
        if not max_offset_s >= 0.0:
            raise ValueError(f"max_offset_s must be >= 0, got {max_offset_s}")
        self.max_offset_ns = int(round(max_offset_s * NS_PER_S))
        self.now_ns: Optional[int] = None  # the latest /clock (ns); None before the first

    def on_clock(self, clock_ns: int) -> bool:
        """Take a /clock stamp; True when it went back (a bag loop or a world reset: the
        caller forgets what it knew of the old timeline)."""
        back = self.now_ns is not None and clock_ns < self.now_ns
        self.now_ns = clock_ns
        return back

    def problem(self, stamp_ns: int) -> Optional[str]:
        """Why an input stamped ``stamp_ns`` is dropped (one line), or None to take it."""
        if self.now_ns is None or self.max_offset_ns == 0:
            return None
        offset = stamp_ns - self.now_ns
        if abs(offset) <= self.max_offset_ns:
            return None
        return (f"stamped {stamp_ns / NS_PER_S:.3f} s, {offset / NS_PER_S:+.3f} s from /clock "
                f"({self.now_ns / NS_PER_S:.3f} s; at most {self.max_offset_ns / NS_PER_S:g} s): dropped")
