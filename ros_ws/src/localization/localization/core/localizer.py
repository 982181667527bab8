"""The localizer: inputs in stamp order -> particle filter -> one estimate per scan.

Pure (no ROS). The node hands over each message as it arrives (wheel rates, gyro rate,
scan, each with its stamp in integer nanoseconds) and calls :meth:`Localizer.process_until`
when it knows every input up to a time has arrived (in lockstep: each instant). Inputs
are then handled strictly by stamp (ties: initial pose, gyro, wheels, scan), so a live run and a bag
replay give the same answer whatever order the messages arrived in.

Odometry is integrated between inputs with a zero-order hold: v from the wheels, the yaw
rate from the gyro when ``use_gyro`` (and a gyro reading is fresh), else from the wheels.
With the gyro, the wheel slip is integrated too: |omega_wheels - omega_gyro| x half the
track (``wheel_track``), the least sliding of the wheels over the ground that explains
the difference. At each scan the odometry motion since the previous scan is applied to
the particles (with noise, more with slip: ``MotionNoise.slip_per_m``), then the scan
weighs them and particles outside the free space die (``footprint``).

A base held by an obstacle while its wheels turn is detected from the scans
(:mod:`.stall`); while it is stalled the particles keep only the gyro's heading change
and the odometry's travel counts as wheel slip (their spread). The same happens at a
scan where the odometry's travel would put every particle into a wall or a table leg.
While held, the scan is also made level by the tilt the accelerometer measures (a base
pushing a wall climbs it: :mod:`.tilt`).
"""
from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

import numpy as np

from .beam_model import BeamModel
from .motion import MotionNoise, arc_step, relative_motion
from .particle_filter import Estimate, ParticleFilter
from .stall import StallConfig, StallDetector
from .tilt import level_scan, tilt_of
from .world_map import Footprint, WorldMap, overlap_depths

NS = 1_000_000_000  # nanoseconds per second
GRAVITY = 9.81  # m/s^2
INITIAL, GYRO, ACCEL, WHEELS, SCAN = 0, 1, 2, 3, 4  # tie order of inputs sharing a stamp


@dataclass
class LocalizerConfig:
    n_particles: int = 500
    seed: int = 0
    initial_pose: Tuple[float, float, float] = (0.0, 0.0, 0.0)  # map x, y (m), yaw (rad)
    initial_std: Tuple[float, float, float] = (0.1, 0.1, 0.05)  # m, m, rad (seed report)
    resample_ess_ratio: float = 0.5  # resample when N_eff < ratio * N
    regularization: float = 0.2  # jitter after resampling, times the cloud's spread
    min_update_ess_ratio: float = 0.1  # temper a scan's update to keep N_eff >= this * N
    motion: MotionNoise = field(default_factory=MotionNoise)
    beams: BeamModel = field(default_factory=BeamModel)
    use_gyro: bool = True  # yaw rate from the gyro instead of the wheels
    use_scans: bool = True  # False: dead reckoning (the benchmark's odometry baseline)
    gyro_timeout_s: float = 0.1  # a gyro reading older than this falls back to the wheels
    sensor_offset: Tuple[float, float] = (0.0, 0.0)  # lidar in base_link (m)
    max_input_gap_s: float = 1.0  # a longer gap between inputs is held, not extrapolated
    late_tolerance_s: float = 0.5  # an input this much older than the last one is dropped;
    # older still is time going back (a bag loop, a sim reset): the filter resets
    # Skid steer: the base turns about a point this far ahead of base_link (m), so it
    # slides sideways at -icr_offset * omega while turning (measured, see the README).
    icr_offset: float = 0.117
    wheel_track: float = 0.45  # m between left and right wheels: slip from the yaw rates
    footprint: Footprint = field(default_factory=Footprint)  # free space: who dies in a wall
    stall: StallConfig = field(default_factory=StallConfig)  # wheels turning, base held
    level_tilted_scans: bool = True  # while held, level the scan by the accelerometer's tilt
    tilt_min: float = 0.02  # rad: smaller tilts are left alone
    tilt_max: float = 0.26  # rad: tilted further the base is climbing something: scans ignored
    tilt_steady: float = 0.035  # rad: ... and once its tilt holds this well, wedged: travel ignored
    tilt_window_s: float = 0.25  # s, the accelerometer is averaged over this long (the base bounces)
    tilt_gravity_tol: float = 0.3  # m/s^2: and its mean must be this close to gravity (at rest)
    scan_height: float = 0.30  # m, the LiDAR above base_link (at the floor)


@dataclass
class PoseOutput:
    stamp_ns: int
    estimate: Estimate
    updated: bool  # the scan weighed the particles (False: no map yet, or a bad scan)
    resampled: bool
    stalled: bool = False  # the wheels turn but the base is held: their travel was not applied


class Localizer:
    def __init__(self, cfg: LocalizerConfig, world: Optional[WorldMap] = None) -> None:
        self.cfg = cfg
        self.world = world
        self.warnings: List[Tuple[str, str]] = []  # (kind, text), drained by the caller
        self._rng = np.random.default_rng(cfg.seed)
        self.stall = StallDetector(cfg.stall)
        self.pf = ParticleFilter(cfg.n_particles, self._rng, cfg.resample_ess_ratio,
                                 cfg.regularization, cfg.min_update_ess_ratio)
        self._queue: list = []
        self._order = itertools.count()  # FIFO among equal (stamp, kind)
        # an input far older than the last one handled resets the filter (time went back)
        # while nothing better tells; a node that hears /clock sets this False and calls
        # time_went_back() when /clock goes back: such an input is then only dropped
        self.resets_on_stamps = True
        self._reset_to_initial()

    # ------------------------------------------------------------------ state
    def reset(self, mean: np.ndarray, cov: np.ndarray, stamp_ns: Optional[int] = None) -> None:
        """(Re)initialise the particles around ``mean`` with covariance ``cov`` (3x3)."""
        self.pf.init_gaussian(np.asarray(mean, dtype=float), np.asarray(cov, dtype=float))
        self._odom = np.zeros(3)  # odometry pose, its own frame
        self._odom_at_scan = np.zeros(3)
        self._slip = 0.0  # m of wheel slip since the last scan
        self._t_ns: Optional[int] = stamp_ns  # time the odometry is integrated up to
        self._t_scan: Optional[int] = stamp_ns
        self._v = 0.0
        self._w_wheels = 0.0
        self._w_gyro: Optional[float] = None
        self._t_gyro = -1
        self._accel_log: list = []  # (stamp ns, specific force (3,)) over the last tilt_window_s
        self._tilt_now: Optional[Tuple[float, float]] = None  # (pitch, roll) at the last scan
        self._tilt_log: list = []  # (stamp ns, |tilt| rad or None) of the scans over tilt_window_s
        self.stall.reset()

    def resume(self, mean: np.ndarray, cov: np.ndarray, stamp_ns: int, v: float, omega: float) -> None:
        """Start again from an estimate of an earlier run at ``stamp_ns`` (crash recovery),
        moving at ``v`` (m/s), ``omega`` (rad/s): the motion from then to the first input
        is integrated at that velocity (up to max_input_gap_s, like any gap)."""
        self.reset(mean, cov, stamp_ns=stamp_ns)
        self._v, self._w_wheels = float(v), float(omega)

    @property
    def motion(self) -> Tuple[float, float]:
        """The body velocity in use: v (m/s), omega (rad/s, the gyro's while fresh)."""
        gyro = self._t_ns is not None and self._gyro_in_use(self._t_ns)
        return self._v, (self._w_gyro if gyro else self._w_wheels)

    def _reset_to_initial(self) -> None:
        self.reset(np.array(self.cfg.initial_pose, dtype=float), np.diag(np.square(self.cfg.initial_std)))

    def time_went_back(self) -> None:
        """The clock went back (a bag loop, a world reset): forget every queued input and
        start again from the initial pose."""
        self._queue.clear()
        self._reset_to_initial()

    def set_map(self, world: WorldMap) -> None:
        self.world = world

    # ------------------------------------------------------------------ inputs
    def add_wheels(self, stamp_ns: int, v: float, omega: float) -> None:
        """Body velocity from the wheel rates: v (m/s), omega (rad/s)."""
        self._push(stamp_ns, WHEELS, (float(v), float(omega)))

    def add_gyro(self, stamp_ns: int, yaw_rate: float) -> None:
        self._push(stamp_ns, GYRO, float(yaw_rate))

    def add_accel(self, stamp_ns: int, specific_force) -> None:
        """The accelerometer's specific force (3,) m/s^2 in base_link, gravity included."""
        self._push(stamp_ns, ACCEL, np.asarray(specific_force, dtype=float).reshape(3))

    def add_initial_pose(self, stamp_ns: int, mean: np.ndarray, cov: np.ndarray) -> None:
        """Re-initialise at ``stamp_ns`` (in stamp order, like every other input)."""
        self._push(stamp_ns, INITIAL, (np.asarray(mean, dtype=float), np.asarray(cov, dtype=float)))

    def add_scan(self, stamp_ns: int, ranges: np.ndarray, angles: np.ndarray) -> None:
        self._push(stamp_ns, SCAN, (np.asarray(ranges, dtype=float), np.asarray(angles, dtype=float)))

    def _push(self, stamp_ns: int, kind: int, data) -> None:
        heapq.heappush(self._queue, (int(stamp_ns), kind, next(self._order), data))

    # ------------------------------------------------------------------ processing
    def process_until(self, until_ns: Optional[int] = None) -> List[PoseOutput]:
        """Handle every queued input stamped <= ``until_ns`` (all when None), in stamp
        order; return the estimates made at scans."""
        out: List[PoseOutput] = []
        while self._queue and (until_ns is None or self._queue[0][0] <= until_ns):
            stamp, kind, _, data = heapq.heappop(self._queue)
            if kind == INITIAL:
                self.reset(*data, stamp_ns=max(stamp, self._t_ns or stamp))
                continue
            if self._t_ns is not None and stamp < self._t_ns:
                if self._t_ns - stamp <= self.cfg.late_tolerance_s * NS or not self.resets_on_stamps:
                    self.warnings.append(("late", f"input stamped {(self._t_ns - stamp) / 1e6:.0f} ms "
                                                  "before the last one handled: dropped"))
                    continue
                self.warnings.append(("time",
                    f"time went back from {self._t_ns / NS:.3f} s to {stamp / NS:.3f} s "
                    "(bag loop or sim reset): filter reset to the initial pose"))
                self._reset_to_initial()
            self._integrate_to(stamp)
            if kind == GYRO:
                self._w_gyro, self._t_gyro = data, stamp
            elif kind == ACCEL:
                self._accel_log.append((stamp, data))
            elif kind == WHEELS:
                self._v, self._w_wheels = data
            else:
                out.append(self._on_scan(stamp, *data))
        return out

    def _gyro_in_use(self, now_ns: int) -> bool:
        fresh = self._w_gyro is not None and now_ns - self._t_gyro <= self.cfg.gyro_timeout_s * NS
        return self.cfg.use_gyro and fresh

    def _integrate_to(self, stamp_ns: int) -> None:
        if self._t_ns is None:
            self._t_ns = self._t_scan = stamp_ns
            return
        dt = (stamp_ns - self._t_ns) / NS
        if dt > self.cfg.max_input_gap_s:
            self.warnings.append(("gap", f"no input for {dt:.2f} s: motion over the gap not integrated"))
        elif dt > 0.0:
            gyro = self._gyro_in_use(self._t_ns)
            w = self._w_gyro if gyro else self._w_wheels
            self._odom = arc_step(self._odom, self._v, w, dt, -self.cfg.icr_offset * w)
            if gyro:  # the wheels' disagreement with the gyro is slip
                self._slip += abs(self._w_wheels - w) * 0.5 * self.cfg.wheel_track * dt
        self._t_ns = stamp_ns

    def _on_scan(self, stamp_ns: int, ranges: np.ndarray, angles: np.ndarray) -> PoseOutput:
        dt = max((stamp_ns - (self._t_scan if self._t_scan is not None else stamp_ns)) / NS, 0.0)
        delta = relative_motion(self._odom_at_scan, self._odom)
        self._odom_at_scan = self._odom.copy()
        self._t_scan = stamp_ns
        problem = check_scan(ranges, angles)
        usable = not problem and self.cfg.use_scans and self.world is not None
        slip = self._slip
        if self.cfg.stall.enabled and self.cfg.use_scans:
            delta, slip = self._check_stall(stamp_ns, delta, slip, ranges, angles, usable)
        climbing = self._climbing(stamp_ns) if self.cfg.use_scans else ""  # dead reckoning: raw
        if climbing == "wedged":  # not driving: only the heading change, the travel as slip
            travel = float(np.hypot(delta[0], delta[1]))
            delta, slip = np.array([0.0, 0.0, delta[2]]), slip + self.cfg.stall.slip_fraction * travel
        before = self.pf.particles.copy() if usable and self.cfg.footprint.enabled and not climbing else None
        self.pf.predict(delta, self.cfg.motion, dt, slip)
        blocked = False
        log_free = None
        if before is not None:
            fp = self.cfg.footprint
            depths = overlap_depths(self.world, self.pf.particles, fp)
            if np.all(depths[0] > fp.margin):
                # the odometry's travel would put every particle into a wall or a table
                # leg: it is the travel that is impossible, so only the heading change is applied
                self.pf.set_particles(before, self.pf.weights)
                travel = float(np.hypot(delta[0], delta[1]))
                self.pf.predict(np.array([0.0, 0.0, delta[2]]), self.cfg.motion, dt,
                                slip + self.cfg.stall.slip_fraction * travel)
                depths = overlap_depths(self.world, self.pf.particles, fp)
                blocked = True
            log_free = fp.log_weights_of(*depths)
        self._slip = 0.0
        offset = self.cfg.sensor_offset
        if usable and (self.stall.stalled or blocked):
            ranges, angles, offset = self._level(ranges, angles)
        if climbing:
            usable = False
        updated = resampled = False
        if problem:
            self.warnings.append(("scan", f"scan at {stamp_ns / NS:.3f} s ignored: {problem}"))
        elif usable:
            resampled = self.pf.update(ranges, angles, self.world, self.cfg.beams, offset, log_free)
            updated = True
        est = self.pf.estimate()
        if self.cfg.stall.enabled:
            self.stall.record(stamp_ns, est.mean, est.cov, self._odom)
        return PoseOutput(stamp_ns, est, updated, resampled,
                          self.stall.stalled or blocked or climbing == "wedged")

    def _tilt(self, stamp_ns: int) -> Optional[Tuple[float, float]]:
        """(pitch, roll) rad of the base from the accelerometer averaged over the last
        tilt_window_s, when that mean is about g (the base not accelerating); else None."""
        horizon = stamp_ns - self.cfg.tilt_window_s * NS
        while self._accel_log and self._accel_log[0][0] <= horizon:
            self._accel_log.pop(0)
        if not self._accel_log:
            return None
        mean = np.mean([f for _, f in self._accel_log], axis=0)
        if abs(float(np.linalg.norm(mean)) - GRAVITY) > self.cfg.tilt_gravity_tol:
            return None
        return tilt_of(mean)

    def _climbing(self, stamp_ns: int) -> str:
        """'' (level enough), 'climbing' or 'wedged': tilted beyond tilt_max the base is
        climbing an obstacle (a wall, the table's edge) and its scan plane cuts the floor
        and the furniture, not the map: scans are ignored. While its tilt still changes
        (by more than tilt_steady over tilt_window_s) the wheels on the floor carry it
        (its wheel odometry is used); once the tilt holds it is wedged and they do not.
        An acceleration cannot fake a tilt beyond 15 degrees: a mean of a > 2.6 m/s^2
        makes |f| exceed g by more than tilt_gravity_tol."""
        tilt = self._tilt(stamp_ns)
        self._tilt_now = tilt
        size = None if tilt is None else max(abs(tilt[0]), abs(tilt[1]))
        self._tilt_log.append((stamp_ns, size))
        while self._tilt_log[0][0] < stamp_ns - self.cfg.tilt_window_s * NS:
            self._tilt_log.pop(0)
        if size is None or size <= self.cfg.tilt_max:
            return ""
        sizes = [v for _, v in self._tilt_log if v is not None]
        state = "climbing" if max(sizes) - min(sizes) > self.cfg.tilt_steady else "wedged"
        self.warnings.append(("tilt", f"{stamp_ns / NS:.3f} s: the base is tilted {math.degrees(size):.0f} deg "
                                      f"({state} on an obstacle): scans ignored" +
                                      (", wheel travel too" if state == "wedged" else "")))
        return state

    def _level(self, ranges: np.ndarray, angles: np.ndarray):
        """(ranges, angles, sensor offset) of the scan made level by the base's tilt (see
        :mod:`.tilt`): only while the base is held, when the accelerometer measures gravity
        alone (driving, it also measures the base's acceleration); averaged over
        tilt_window_s (right after the impact the base bounces) and only when its mean is
        about g."""
        cfg = self.cfg
        if not cfg.level_tilted_scans or self._tilt_now is None:
            return ranges, angles, cfg.sensor_offset
        pitch, roll = self._tilt_now
        if max(abs(pitch), abs(roll)) < cfg.tilt_min:
            return ranges, angles, cfg.sensor_offset  # standing level
        return level_scan(ranges, angles, pitch, roll, self.cfg.sensor_offset, self.cfg.scan_height)

    def _check_stall(self, stamp_ns: int, delta: np.ndarray, slip: float, ranges: np.ndarray,
                     angles: np.ndarray, usable: bool) -> Tuple[np.ndarray, float]:
        """The motion and slip to apply at this scan: the odometry's, or while the base is
        stalled the heading change only, its travel counted as slip (see :mod:`.stall`)."""
        was = self.stall.stalled
        stalled = self.stall.check(stamp_ns, self._odom, self.world, self.cfg.beams,
                                   ranges if usable else None, angles, self.cfg.sensor_offset)
        if stalled != was:
            self.warnings.append(("stall", f"{stamp_ns / NS:.3f} s: the wheels turn but the scans say the "
                                           "base stands still: wheel travel not trusted") if stalled else
                                 ("unstall", f"{stamp_ns / NS:.3f} s: the base moves again: wheel odometry "
                                             "trusted"))
        if not stalled:
            return delta, slip
        travel = float(np.hypot(delta[0], delta[1]))
        return np.array([0.0, 0.0, delta[2]]), slip + self.cfg.stall.slip_fraction * travel


def scan_arrays(ranges, angle_min: float, angle_increment: float, range_min: float,
                range_max: float) -> Tuple[np.ndarray, np.ndarray]:
    """A LaserScan's ranges and beam angles (rad) as arrays: beyond range_max is +inf (no
    return, REP 117), below range_min NaN (too close to trust)."""
    r = np.asarray(ranges, dtype=float).copy()
    r[r > range_max] = np.inf
    r[r < range_min] = np.nan
    return r, angle_min + angle_increment * np.arange(r.size)


def check_scan(ranges: np.ndarray, angles: np.ndarray) -> str:
    """Why a scan cannot weigh the particles ('' when it can)."""
    if ranges.ndim != 1 or ranges.size == 0:
        return "no ranges"
    if angles.shape != ranges.shape:
        return f"{ranges.size} ranges but {angles.size} beam angles"
    if not np.isfinite(angles).all():
        return "beam angles are not finite"
    if np.isnan(ranges).all():
        return "every range is NaN"
    if (ranges[~np.isnan(ranges)] < 0).any():
        return "negative ranges"
    return ""


def wheel_velocity(rates: Sequence[float], wheel_radius: float, track: float) -> Tuple[float, float]:
    """(v m/s, omega rad/s) from wheel rates (rad/s) in the order FL, FR, BL, BR."""
    fl, fr, bl, br = rates
    left, right = (fl + bl) / 2.0, (fr + br) / 2.0
    return wheel_radius * (left + right) / 2.0, wheel_radius * (right - left) / track


def pose_covariance_3x3(cov6: Sequence[float]) -> np.ndarray:
    """The x, y, yaw block of a row-major 6x6 ROS pose covariance."""
    c = np.asarray(cov6, dtype=float).reshape(6, 6)
    idx = [0, 1, 5]
    return c[np.ix_(idx, idx)]


def pose_covariance_6x6(cov3: np.ndarray) -> List[float]:
    """A 3x3 x, y, yaw covariance into a row-major 6x6 (z, roll, pitch unknown: 0)."""
    c = np.zeros((6, 6))
    idx = [0, 1, 5]
    c[np.ix_(idx, idx)] = cov3
    return c.ravel().tolist()
