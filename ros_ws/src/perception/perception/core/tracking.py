"""Fusing detections over frames in the map frame.

:class:`PositionTrack` is a Kalman filter with a static-position model: the
state is the object's position (m), the motion model is the identity plus a small
process noise (the object may be nudged), and each detection is a direct measurement
with its own covariance. A detection whose squared Mahalanobis distance exceeds the
gate is rejected; when ``reinit_after`` consecutive rejected detections agree with each
other (the object was pushed), the track restarts from them instead of staying frozen.

:class:`EmaTrack` reproduces the seed report's target filter for comparison: an
exponential moving average with a 2 m jump gate (active after 5 detections) and a
height gate z in [0.55, 1.0] m.

:class:`SceneMap` keeps the target track, one track per cube colour (with yaw) and the
table plane.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from .cubes import CubeDetection, QUARTER_TURN, wrap_quarter
from .plane import Plane
from .target import TargetDetection

# chi-square quantiles at 99 % for 1..3 degrees of freedom (gate defaults)
CHI2_99 = {1: 6.635, 2: 9.210, 3: 11.345}


class UpdateOutcome(enum.Enum):
    INITIALISED = "initialised"  # first detection started the track
    ACCEPTED = "accepted"  # fused
    REJECTED = "rejected"  # outside the gate, kept as a re-initialisation candidate
    REINITIALISED = "reinitialised"  # consistent rejected detections restarted the track


@dataclass(frozen=True)
class TrackParams:
    process_noise_m: float = 0.002  # std dev of the position random walk per update (m)
    gate_chi2: Optional[float] = None  # Mahalanobis^2 gate; None: 99 % for the dimension
    reinit_after: int = 3  # consecutive rejected, mutually consistent detections (count)
    reinit_spread_m: float = 0.15  # they must lie within this of their mean (m)
    min_measurement_std_m: float = 0.003  # floor on each axis of a detection's std dev (m)


@dataclass(frozen=True)
class EmaParams:
    """The seed report's configuration (its alpha was not stated; 0.3 is assumed)."""
    alpha: float = 0.3  # weight of the new detection (0..1)
    jump_gate_m: float = 2.0  # reject detections this far from the estimate (m) ...
    gate_after: int = 5  # ... once this many detections were accepted
    z_range_m: Optional[Tuple[float, float]] = (0.55, 1.0)  # height gate (m); None disables


class PositionTrack:
    """Kalman filter on a static position of dimension ``dim`` (2 or 3), map frame."""

    def __init__(self, z: np.ndarray, R: np.ndarray, params: TrackParams = TrackParams()):
        self.params = params
        self.dim = int(np.asarray(z).size)
        self.gate = params.gate_chi2 if params.gate_chi2 is not None else CHI2_99[self.dim]
        self._pending: List[np.ndarray] = []
        self.n_updates = 0
        self.n_rejected = 0
        self._start(np.asarray(z, dtype=float), self._floor(R))

    def _floor(self, R: np.ndarray) -> np.ndarray:
        R = np.array(R, dtype=float).reshape(self.dim, self.dim)
        return R + self.params.min_measurement_std_m ** 2 * np.eye(self.dim)

    def _start(self, z: np.ndarray, R: np.ndarray) -> None:
        self.x = z.reshape(self.dim, 1).copy()  # m, a column
        self.P = R.copy()  # m^2
        self.Q = self.params.process_noise_m ** 2 * np.eye(self.dim)  # m^2 per update
        self.n_updates = 1
        self._pending = []

    @property
    def position(self) -> np.ndarray:
        """Estimated position (dim,) m."""
        return self.x.reshape(-1).copy()

    @property
    def covariance(self) -> np.ndarray:
        """Estimate covariance (dim, dim) m^2."""
        return self.P.copy()

    def mahalanobis2(self, z: np.ndarray, R: np.ndarray) -> float:
        """Squared Mahalanobis distance of a detection from the predicted estimate."""
        y = np.asarray(z, dtype=float).reshape(-1) - self.position
        S = self.P + self.Q + self._floor(R)
        return float(y @ np.linalg.solve(S, y))

    def _fuse(self, z: np.ndarray, R: np.ndarray) -> None:
        """One Kalman step of the static-position model (state and measurement are the
        position: F = H = I): predict P + Q, then update with the Joseph form
        P = (I - K) P (I - K)' + K R K', numerically stable for any gain."""
        self.P = self.P + self.Q
        y = z.reshape(self.dim, 1) - self.x
        K = np.dot(self.P, np.linalg.inv(self.P + R))
        self.x = self.x + np.dot(K, y)
        I_K = np.eye(self.dim) - K
        self.P = np.dot(np.dot(I_K, self.P), I_K.T) + np.dot(np.dot(K, R), K.T)

    def update(self, z: np.ndarray, R: np.ndarray) -> UpdateOutcome:
        """Fuse detection ``z`` (dim,) m with covariance ``R`` (dim, dim) m^2."""
        z = np.asarray(z, dtype=float).reshape(-1)
        R = self._floor(R)
        if self.mahalanobis2(z, R) > self.gate:
            self.n_rejected += 1
            self._pending.append(z)
            if len(self._pending) > self.params.reinit_after:
                self._pending.pop(0)
            if len(self._pending) == self.params.reinit_after:
                pend = np.array(self._pending)
                mean = pend.mean(axis=0)
                if np.all(np.linalg.norm(pend - mean, axis=1) <= self.params.reinit_spread_m):
                    spread = np.cov(pend.T).reshape(self.dim, self.dim) if len(pend) > 1 else 0.0
                    self._start(mean, R + spread)
                    return UpdateOutcome.REINITIALISED
            return UpdateOutcome.REJECTED
        self._pending = []
        self._fuse(z, R)
        self.n_updates += 1
        return UpdateOutcome.ACCEPTED


class EmaTrack:
    """The seed report's smoother: EMA with a jump gate and a height gate."""

    def __init__(self, params: EmaParams = EmaParams()):
        self.params = params
        self.estimate: Optional[np.ndarray] = None
        self.n_accepted = 0

    def update(self, z: np.ndarray) -> bool:
        """Offer detection ``z`` (3,) m; True when it was accepted into the estimate."""
        z = np.asarray(z, dtype=float).reshape(-1)
        p = self.params
        if p.z_range_m is not None and z.size >= 3 and not (p.z_range_m[0] <= z[2] <= p.z_range_m[1]):
            return False
        if self.estimate is None:
            self.estimate = z.copy()
        else:
            if self.n_accepted >= p.gate_after and np.linalg.norm(z - self.estimate) > p.jump_gate_m:
                return False
            self.estimate = p.alpha * z + (1.0 - p.alpha) * self.estimate
        self.n_accepted += 1
        return True


@dataclass
class CubeTrack:
    """A cube's fused (x, y) position track and its yaw (rad, [-pi/4, pi/4))."""
    color: str
    track: PositionTrack
    yaw: float
    yaw_weight: float = 1.0  # accumulated inverse variance of the yaw (1/rad^2)


@dataclass(frozen=True)
class SceneMapParams:
    target: TrackParams = field(default_factory=TrackParams)
    cube: TrackParams = field(default_factory=lambda: TrackParams(process_noise_m=0.005,
                                                                   reinit_spread_m=0.2))
    min_target_confidence: float = 0.2  # detections below this are not fused (0..1)
    yaw_std_floor_rad: float = math.radians(2.0)  # floor on a detection's yaw std dev (rad)
    plane_reinit_m: float = 0.05  # a plane this far (height) from the kept one replaces it (m)


class SceneMap:
    """What perception has seen so far: target, cubes by colour, table plane (map frame)."""

    def __init__(self, params: SceneMapParams = SceneMapParams()):
        self.params = params
        self.target: Optional[PositionTrack] = None
        self.cubes: Dict[str, CubeTrack] = {}
        self.table: Optional[Plane] = None
        self._table_weight = 0.0

    def update_target(self, det: Optional[TargetDetection]) -> Optional[UpdateOutcome]:
        """Fuse a target detection (None or low confidence: nothing happens, returns None)."""
        if det is None or det.confidence < self.params.min_target_confidence:
            return None
        if self.target is None:
            self.target = PositionTrack(det.position, det.covariance, self.params.target)
            return UpdateOutcome.INITIALISED
        return self.target.update(det.position, det.covariance)

    def update_cube(self, det: CubeDetection) -> UpdateOutcome:
        """Fuse a cube detection into the track of its colour."""
        ct = self.cubes.get(det.color)
        yaw_var = max(det.yaw_std, self.params.yaw_std_floor_rad) ** 2
        if ct is None:
            self.cubes[det.color] = CubeTrack(det.color, PositionTrack(det.position[:2], det.covariance,
                                                                       self.params.cube),
                                              det.yaw, 1.0 / yaw_var)
            return UpdateOutcome.INITIALISED
        outcome = ct.track.update(det.position[:2], det.covariance)
        if outcome is UpdateOutcome.REINITIALISED:
            ct.yaw, ct.yaw_weight = det.yaw, 1.0 / yaw_var
        elif outcome is UpdateOutcome.ACCEPTED:
            # weighted mean on the quarter-turn circle
            diff = wrap_quarter(det.yaw - ct.yaw)
            w_new = 1.0 / yaw_var
            ct.yaw = wrap_quarter(ct.yaw + diff * w_new / (ct.yaw_weight + w_new))
            ct.yaw_weight += w_new
        return outcome

    def update_table(self, plane: Optional[Plane]) -> None:
        """Average the table plane over frames, weighted by inlier count; a plane far
        from the kept one (heights at the new plane's centroid differ by more than
        ``plane_reinit_m``) replaces it."""
        if plane is None:
            return
        w = float(np.count_nonzero(plane.inliers))
        if (self.table is None or abs(plane.height - self.table.height_at(*plane.centroid[:2]))
                > self.params.plane_reinit_m):
            self.table, self._table_weight = plane, w
            return
        total = self._table_weight + w
        n = (self.table.normal * self._table_weight + plane.normal * w) / total
        n /= np.linalg.norm(n)
        d = (self.table.offset * self._table_weight + plane.offset * w) / total
        rms = math.sqrt((self.table.rms_m ** 2 * self._table_weight + plane.rms_m ** 2 * w) / total)
        c = (self.table.centroid * self._table_weight + plane.centroid * w) / total
        self.table = Plane(normal=n, offset=float(d), inliers=plane.inliers, rms_m=rms, centroid=c)
        self._table_weight = total

    def update(self, result) -> Dict[str, object]:
        """Fuse one :class:`perception.core.pipeline.FrameResult`; returns the outcome per
        object ("target", cube colours)."""
        outcomes: Dict[str, object] = {"target": self.update_target(result.target)}
        for det in result.cubes:
            outcomes[det.color] = self.update_cube(det)
        self.update_table(result.table)
        return outcomes


__all__ = ["CHI2_99", "CubeTrack", "EmaParams", "EmaTrack", "PositionTrack", "QUARTER_TURN",
           "SceneMap", "SceneMapParams", "TrackParams", "UpdateOutcome"]
