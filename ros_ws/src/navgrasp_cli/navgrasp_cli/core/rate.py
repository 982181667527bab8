"""Publishing-rate statistics of `ros2 topic hz`, from message arrival times in ns.

Pure: arrival times are passed in, so tests feed synthetic clocks.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Deque, Optional

NS_PER_S = 1_000_000_000
DEFAULT_WINDOW_SIZE = 10000      # intervals, as ros2cli
REPORT_PERIOD_NS = NS_PER_S      # one report per second of arrivals


@dataclass(frozen=True)
class RateReport:
    """Statistics over the intervals in the window (seconds; rate in Hz)."""

    rate_hz: float
    min_s: float
    max_s: float
    std_dev_s: float
    window: int

    def format(self) -> str:
        """The two lines ros2cli prints."""
        return (f"average rate: {self.rate_hz:.3f}\n"
                f"\tmin: {self.min_s:.3f}s max: {self.max_s:.3f}s "
                f"std dev: {self.std_dev_s:.5f}s window: {self.window}")


class RateMonitor:
    """Arrival intervals of the last `window_size` messages and a once-a-second report."""

    def __init__(self, window_size: int = DEFAULT_WINDOW_SIZE,
                 report_period_ns: int = REPORT_PERIOD_NS) -> None:
        if window_size < 1:
            raise ValueError("window size must be at least 1")
        self._intervals: Deque[int] = deque(maxlen=window_size)
        self._last_ns: Optional[int] = None
        self._last_report_ns: Optional[int] = None
        self._report_period_ns = report_period_ns

    def add(self, arrival_ns: int) -> None:
        """One message arrived at arrival_ns; a clock that jumps back restarts the window."""
        if self._last_ns is not None and arrival_ns >= self._last_ns:
            self._intervals.append(arrival_ns - self._last_ns)
        else:
            self._intervals.clear()
            self._last_report_ns = None
        self._last_ns = arrival_ns

    def statistics(self) -> Optional[RateReport]:
        """Statistics of the current window; None before the second message."""
        if not self._intervals:
            return None
        n = len(self._intervals)
        mean = sum(self._intervals) / n
        std = math.sqrt(sum((x - mean) ** 2 for x in self._intervals) / n)
        return RateReport(rate_hz=NS_PER_S / mean if mean > 0 else 0.0,
                          min_s=min(self._intervals) / NS_PER_S,
                          max_s=max(self._intervals) / NS_PER_S,
                          std_dev_s=std / NS_PER_S, window=n)

    def due_report(self) -> Optional[RateReport]:
        """A report when a report period of arrivals passed since the last one, else None.

        The first call with data only starts the period (as ros2cli: the first line comes
        about a second after the first messages).
        """
        if not self._intervals or self._last_ns is None:
            return None
        if self._last_report_ns is None:
            self._last_report_ns = self._last_ns
            return None
        if self._last_ns < self._last_report_ns + self._report_period_ns:
            return None
        self._last_report_ns = self._last_ns
        return self.statistics()
