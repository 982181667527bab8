"""Stall detection: the wheels turn but the base does not move (held by a wall, the
table, a cube it cannot push).

Pure numpy. Nothing in the wheel rates shows a stall, and the gyro only shows it when the
base was meant to turn. The LiDAR does: at each scan the scan is scored (beam model, one
pose each, against the static map) at two poses, both starting from the filter's estimate
``window_s`` ago: moved by the odometry since then, and held (the gyro's heading change
only, no travel). The base counts as stalled once their log-likelihood ratio
log p(z | held) - log p(z | moved) exceeds ``threshold``, and until it falls below
``release``. Over a window the odometry's travel (7.5 cm at 0.3 m/s over 0.25 s) is three
times the beams' noise, so one scan decides; between consecutive scans (1.5 cm) it would
not. No test while the odometry travelled less than ``min_travel`` over the window (the
base is not stalled: there is nothing to distrust) or while the cloud was wider than
``max_spread`` (the estimate is no reference). While stalled, the localizer moves the
particles by the heading change only and counts the odometry's travel as wheel slip
(scaled by ``slip_fraction``), so their spread lets a base that creeps after all be
followed by the scans.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Deque, Optional, Sequence

import numpy as np

from .beam_model import BeamModel
from .motion import compose, relative_motion
from .world_map import WorldMap, expected_ranges


@dataclass
class StallConfig:
    enabled: bool = True
    window_s: float = 0.25  # s, the test compares the scan with the estimate this long ago
    min_travel: float = 0.03  # m of odometry travel over the window below which nothing is tested
    threshold: float = 10.0  # log-likelihood ratio (nats) above which the base is stalled
    release: float = 0.0  # ... and below which a stalled base moves again
    slip_fraction: float = 0.5  # while stalled, this fraction of the odometry travel counts as slip
    max_spread: float = 0.1  # m, no test while the cloud's position std exceeds this

    def __post_init__(self) -> None:
        for name in ("window_s", "min_travel", "slip_fraction", "max_spread"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"StallConfig.{name} must be finite and >= 0, got {value!r}")
        if not (math.isfinite(self.threshold) and math.isfinite(self.release) and self.release <= self.threshold):
            raise ValueError(f"StallConfig needs finite release <= threshold, got {self.release}, {self.threshold}")


def held_vs_moved(world: WorldMap, model: BeamModel, pose: np.ndarray, delta: np.ndarray,
                  ranges: np.ndarray, angles: np.ndarray,
                  sensor_offset: Sequence[float] = (0.0, 0.0)) -> float:
    """log p(scan | held) - log p(scan | moved): ``pose`` (3,) the estimate some time ago,
    ``delta`` (3,) the odometry motion since (robot frame); held keeps only its heading
    change. Scored against ``world``'s static part only (walls, table legs): a cube being
    pushed moves with the base, so its beams would say "held" while the base drives.
    > 0: the scan says the base stood still."""
    d = np.asarray(delta, dtype=float)
    static = world.split()[0]
    poses = np.stack([compose(pose, np.array([0.0, 0.0, d[2]])), compose(pose, d)])
    ll = model.log_likelihood(expected_ranges(static, poses, angles, model.cast_range, sensor_offset), ranges)
    return float(ll[0] - ll[1])


@dataclass
class _Past:
    stamp_ns: int
    mean: np.ndarray  # the estimate after that scan
    odom: np.ndarray  # the odometry pose at that scan
    spread: float  # m, the cloud's position std then


class StallDetector:
    """The recent estimates and the stalled state; see the module docstring."""

    def __init__(self, cfg: StallConfig) -> None:
        self.cfg = cfg
        self._past: Deque[_Past] = deque()
        self.stalled = False
        self.llr: Optional[float] = None  # of the last test (None: none made)

    def reset(self) -> None:
        self._past.clear()
        self.stalled = False
        self.llr = None

    def check(self, stamp_ns: int, odom: np.ndarray, world: Optional[WorldMap], model: BeamModel,
              ranges: Optional[np.ndarray], angles: Optional[np.ndarray],
              sensor_offset: Sequence[float] = (0.0, 0.0)) -> bool:
        """At a scan stamped ``stamp_ns`` with the odometry at ``odom`` (its own frame):
        is the base stalled? ``ranges`` None: no usable scan (the state is kept)."""
        self.llr = None
        if not self.cfg.enabled:
            return False
        ref = self._reference(stamp_ns)
        if ref is None:
            return self.stalled
        delta = relative_motion(ref.odom, odom)
        if math.hypot(delta[0], delta[1]) < self.cfg.min_travel:
            self.stalled = False  # the wheels hardly turn: nothing to distrust
            return False
        if ranges is None or world is None or ref.spread > self.cfg.max_spread:
            return self.stalled
        self.llr = held_vs_moved(world, model, ref.mean, delta, ranges, angles, sensor_offset)
        self.stalled = self.llr > (self.cfg.release if self.stalled else self.cfg.threshold)
        return self.stalled

    def record(self, stamp_ns: int, mean: np.ndarray, cov: np.ndarray, odom: np.ndarray) -> None:
        """The estimate (mean (3,), cov (3, 3)) after the scan at ``stamp_ns``, and the odometry."""
        spread = float(np.sqrt(max(np.linalg.eigvalsh(cov[:2, :2]).max(), 0.0)))
        self._past.append(_Past(int(stamp_ns), np.array(mean, dtype=float), np.array(odom, dtype=float), spread))
        horizon = stamp_ns - 2 * self.cfg.window_s * 1e9
        while len(self._past) > 1 and self._past[1].stamp_ns <= horizon:
            self._past.popleft()

    def _reference(self, stamp_ns: int) -> Optional[_Past]:
        """The latest recorded scan at least window_s before ``stamp_ns`` (None: none yet)."""
        best = None
        for past in self._past:
            if past.stamp_ns <= stamp_ns - self.cfg.window_s * 1e9:
                best = past
            else:
                break
        return best
