"""Statistics of `ros2 topic bw` and `ros2 topic delay`, from plain numbers (ns, bytes).

Pure: times are passed in, so tests feed synthetic clocks.
"""
from __future__ import annotations

import math
from collections import deque
from typing import Deque, Optional, Tuple

DEFAULT_WINDOW_SIZE = 100   # messages, as ros2cli's bw and delay
NS_PER_S = 1_000_000_000
KILO = 1000.0


def _size_text(num_bytes: float, scale: float, unit: str) -> str:
    return f"{num_bytes:.0f} {unit}" if scale == 1 else f"{num_bytes / scale:.2f} {unit}"


class Bandwidth:
    """Sizes and arrival times of the last ``window`` messages of a topic."""

    def __init__(self, window: int = DEFAULT_WINDOW_SIZE) -> None:
        self.window = window
        self.samples: Deque[Tuple[int, int]] = deque(maxlen=window)  # (arrival ns, bytes)

    def add(self, now_ns: int, size: int) -> None:
        self.samples.append((now_ns, size))

    def report(self, now_ns: int) -> Optional[str]:
        """ros2cli's two lines ('1.23 KB/s from 100 messages', then the sizes), or None
        before two messages."""
        if len(self.samples) < 2 or now_ns <= self.samples[0][0]:
            return None
        sizes = [s for _, s in self.samples]
        rate = sum(sizes) / ((now_ns - self.samples[0][0]) / NS_PER_S)
        scale, unit = (1, "B") if rate < KILO else (KILO, "KB") if rate < KILO * KILO \
            else (KILO * KILO, "MB")
        mean, low, high = (_size_text(v, scale, unit)
                           for v in (sum(sizes) / len(sizes), min(sizes), max(sizes)))
        return (f"{_size_text(rate, scale, unit)}/s from {len(sizes)} messages\n"
                f"\tMessage size mean: {mean} min: {low} max: {high}")


class Delay:
    """Receive time minus header stamp of the last ``window`` messages (ns)."""

    def __init__(self, window: int = DEFAULT_WINDOW_SIZE) -> None:
        self.delays: Deque[int] = deque(maxlen=window)
        self._new = False

    def add(self, receive_ns: int, stamp_ns: int) -> None:
        self.delays.append(receive_ns - stamp_ns)
        self._new = True

    def report(self) -> Optional[str]:
        """ros2cli's lines ('average delay: 0.012' and min/max/std dev/window); 'no new
        messages' when none came since the last report; None before the first."""
        if not self.delays:
            return None
        if not self._new:
            return "no new messages"
        self._new = False
        n = len(self.delays)
        mean = sum(self.delays) / n
        std = math.sqrt(sum((d - mean) ** 2 for d in self.delays) / n)
        return (f"average delay: {mean / NS_PER_S:.3f}\n"
                f"\tmin: {min(self.delays) / NS_PER_S:.3f}s max: {max(self.delays) / NS_PER_S:.3f}s "
                f"std dev: {std / NS_PER_S:.5f}s window: {n}")
