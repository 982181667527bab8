"""A particle filter over planar poses [x (m), y (m), yaw (rad)] in the map frame.

Pure numpy. One step is :meth:`ParticleFilter.predict` (sampled odometry motion, see
:mod:`.motion`) then :meth:`ParticleFilter.update` (LiDAR beam model, see
:mod:`.beam_model`, against :mod:`.world_map`). Weights are multiplied in log space and
the cloud is resampled (low-variance) only when the effective sample size drops below
``resample_ess_ratio * N``. All randomness comes from the Generator given at
construction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from .beam_model import BeamModel
from .motion import MotionNoise, sample_motion, wrap_angle
from .world_map import WorldMap, expected_ranges

COV_JITTER = 1e-12  # added to the covariance diagonal (m^2, rad^2) when it is singular


@dataclass
class Estimate:
    """Weighted summary of the cloud.

    ``mean``: (3,) [x m, y m, yaw rad] (yaw the circular mean, in [-pi, pi));
    ``cov``: (3, 3) weighted covariance (m^2, m rad, rad^2), yaw deviations wrapped;
    ``n_eff``: effective sample size 1 / sum(w^2), between 1 and N.
    """
    mean: np.ndarray
    cov: np.ndarray
    n_eff: float


def low_variance_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(N,) indices drawn by low-variance (systematic) resampling of ``weights`` (N,).

    One uniform offset from ``rng``, then N equally spaced pointers into the cumulative
    weights: particle i is copied floor(N w_i) or ceil(N w_i) times. ``weights`` need not
    be normalised but must be finite, non-negative and not all zero (ValueError).
    """
    w = np.asarray(weights, dtype=float).reshape(-1)
    n = w.size
    if n == 0:
        raise ValueError("low_variance_resample: no weights")
    if not np.all(np.isfinite(w)) or np.any(w < 0.0):
        raise ValueError("low_variance_resample: weights must be finite and >= 0")
    cum = np.cumsum(w)
    total = cum[-1]
    if total <= 0.0:
        raise ValueError("low_variance_resample: weights sum to 0")
    cum /= total
    cum[-1] = 1.0  # pointers are < 1, so every pointer finds a particle
    pointers = (rng.uniform(0.0, 1.0) + np.arange(n)) / n
    return np.minimum(np.searchsorted(cum, pointers, side="right"), n - 1)


class ParticleFilter:
    """N weighted pose hypotheses; see the module docstring."""

    def __init__(self, n_particles: int, rng: np.random.Generator,
                 resample_ess_ratio: float = 0.5, regularization: float = 0.0,
                 min_update_ess_ratio: float = 0.0) -> None:
        if int(n_particles) != n_particles or n_particles < 1:
            raise ValueError(f"n_particles must be a positive integer, got {n_particles!r}")
        if not (0.0 <= resample_ess_ratio <= 1.0):
            raise ValueError(f"resample_ess_ratio must be in [0, 1], got {resample_ess_ratio!r}")
        if not isinstance(rng, np.random.Generator):
            raise ValueError("rng must be a numpy.random.Generator")
        self._n = int(n_particles)
        self._rng = rng
        self.resample_ess_ratio = float(resample_ess_ratio)
        if not (0.0 <= regularization <= 1.0):
            raise ValueError(f"regularization must be in [0, 1], got {regularization!r}")
        self.regularization = float(regularization)
        if not (0.0 <= min_update_ess_ratio < 1.0):
            raise ValueError(f"min_update_ess_ratio must be in [0, 1), got {min_update_ess_ratio!r}")
        self.min_update_ess_ratio = float(min_update_ess_ratio)
        self._particles = np.zeros((self._n, 3))
        self._weights = np.full(self._n, 1.0 / self._n)

    # ------------------------------------------------------------------ state
    @property
    def n_particles(self) -> int:
        return self._n

    @property
    def particles(self) -> np.ndarray:
        """(N, 3) poses [x m, y m, yaw rad] (a read-only view)."""
        view = self._particles.view()
        view.setflags(write=False)
        return view

    @property
    def weights(self) -> np.ndarray:
        """(N,) normalised weights, summing to 1 (a read-only view)."""
        view = self._weights.view()
        view.setflags(write=False)
        return view

    @property
    def n_eff(self) -> float:
        """Effective sample size 1 / sum(w^2), in [1, N]."""
        return float(1.0 / np.dot(self._weights, self._weights))

    def set_particles(self, particles: np.ndarray, weights: Optional[np.ndarray] = None) -> None:
        """Replace the cloud: ``particles`` (N, 3); ``weights`` (N,) (uniform when None)."""
        p = np.array(particles, dtype=float).reshape(-1, 3)
        if p.shape[0] != self._n or not np.all(np.isfinite(p)):
            raise ValueError(f"particles must be ({self._n}, 3) and finite")
        if weights is None:
            w = np.full(self._n, 1.0 / self._n)
        else:
            w = np.array(weights, dtype=float).reshape(-1)
            if w.shape[0] != self._n or not np.all(np.isfinite(w)) or np.any(w < 0.0) \
                    or w.sum() <= 0.0:
                raise ValueError(f"weights must be ({self._n},), finite, >= 0, not all 0")
            w = w / w.sum()
        p[:, 2] = wrap_angle(p[:, 2])
        self._particles, self._weights = p, w

    def init_gaussian(self, mean: Sequence[float], cov: np.ndarray) -> None:
        """Draw N particles from N(mean (3,), cov (3, 3)); uniform weights."""
        m = np.asarray(mean, dtype=float).reshape(3)
        c = np.asarray(cov, dtype=float).reshape(3, 3)
        if not (np.all(np.isfinite(m)) and np.all(np.isfinite(c))):
            raise ValueError("init_gaussian: mean and cov must be finite")
        c = 0.5 * (c + c.T)
        vals, vecs = np.linalg.eigh(c)
        if vals.min() < -COV_JITTER * max(1.0, float(np.abs(vals).max())):
            raise ValueError("init_gaussian: cov must be positive semi-definite")
        root = vecs * np.sqrt(np.clip(vals, 0.0, None))  # root @ root.T == cov
        p = m + self._rng.standard_normal((self._n, 3)) @ root.T
        p[:, 2] = wrap_angle(p[:, 2])
        self._particles = p
        self._weights = np.full(self._n, 1.0 / self._n)

    # ------------------------------------------------------------------ steps
    def predict(self, delta: Sequence[float], noise: MotionNoise, dt: float, slip: float = 0.0) -> None:
        """Move every particle by the robot-frame odometry motion ``delta`` (3,)
        [dx m, dy m, dyaw rad] over ``dt`` s (``slip`` m of wheel slip), each with its
        own noise draw."""
        self._particles = sample_motion(self._particles, np.asarray(delta, dtype=float),
                                        noise, self._rng, dt, slip)

    def update(self, measured: np.ndarray, beam_angles: np.ndarray, world: WorldMap,
               model: BeamModel, sensor_offset: Sequence[float] = (0.0, 0.0),
               log_free: Optional[np.ndarray] = None) -> bool:
        """Weigh the particles by the scan ``measured`` (B,) m at ``beam_angles`` (B,)
        rad (base_link, sensor at ``sensor_offset`` m), then resample when
        N_eff < resample_ess_ratio * N. Returns True when it resampled.

        ``log_free`` (N,): the particles' free-space log-weights
        (:meth:`~.world_map.Footprint.log_weights`: -inf for those in a wall or a table
        leg), part of the prior, never tempered.

        When no particle has a finite likelihood (a scan that fits nowhere) the weights
        are left unchanged and nothing is resampled.
        """
        expected_static = None
        if model.p_moved > 0.0 and any(b.movable for b in world.boxes):
            expected, expected_static = expected_ranges(world, self._particles, beam_angles,
                                                        model.cast_range, sensor_offset,
                                                        split_movable=True)
        else:
            expected = expected_ranges(world, self._particles, beam_angles, model.cast_range,
                                       sensor_offset)
        log_lik = model.log_likelihood(expected, measured, expected_static)
        with np.errstate(divide="ignore"):
            log_prior = np.log(self._weights)
        if log_free is not None:
            log_prior = log_prior + log_free
        beta = tempering(log_prior, log_lik, self.min_update_ess_ratio * self._n)
        log_w = log_prior + beta * log_lik
        top = np.max(log_w)
        if not math.isfinite(top):
            return False
        w = np.exp(log_w - top)
        self._weights = w / w.sum()
        if self.n_eff < self.resample_ess_ratio * self._n:
            self.resample()
            return True
        return False

    def resample(self) -> None:
        """Low-variance resampling now; weights reset to 1/N.

        With ``regularization`` h > 0 (a regularised particle filter) each copy is then
        moved by a Gaussian draw with covariance h^2 times the weighted cloud's
        covariance before resampling: copies of one particle spread out again, so a
        cloud that collapsed onto a slightly wrong pose while the robot stands still
        (no motion noise to explore with) can still move to the right one. The jitter
        shrinks with the cloud, so a well-localized filter is hardly disturbed.
        """
        cov = weighted_estimate(self._particles, self._weights).cov if self.regularization else None
        idx = low_variance_resample(self._weights, self._rng)
        self._particles = self._particles[idx]
        self._weights = np.full(self._n, 1.0 / self._n)
        if cov is not None:
            vals, vecs = np.linalg.eigh(cov)  # PSD: a square root that tolerates rank loss
            root = vecs * np.sqrt(np.clip(vals, 0.0, None))
            jitter = self._rng.standard_normal((self._n, 3)) @ root.T * self.regularization
            self._particles = self._particles + jitter
            self._particles[:, 2] = wrap_angle(self._particles[:, 2])

    def estimate(self) -> Estimate:
        """Weighted mean (circular for yaw), covariance and N_eff of the cloud."""
        return weighted_estimate(self._particles, self._weights)


def _ess(log_w: np.ndarray) -> float:
    finite = np.isfinite(log_w)
    if not finite.any():
        return 0.0
    w = np.exp(log_w[finite] - log_w[finite].max())
    return float(w.sum() ** 2 / np.dot(w, w))


def tempering(log_prior: np.ndarray, log_lik: np.ndarray, min_ess: float,
              iterations: int = 20) -> float:
    """The largest exponent beta in (0, 1] for which the weights prior * lik^beta keep an
    effective sample size of at least ``min_ess`` (1.0 when the full update does).

    Adaptive tempering: when the cloud is much wider than the likelihood (after a bad
    initial pose) a full update would put all weight on the one particle that happens to
    fit best, often in a wrong mode; a tempered update keeps many hypotheses and later
    scans narrow them down. While tracking, the full update keeps enough particles and
    beta is 1.
    """
    if min_ess <= 0.0 or _ess(log_prior + log_lik) >= min_ess:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if _ess(log_prior + mid * log_lik) >= min_ess:
            lo = mid
        else:
            hi = mid
    return max(lo, 1e-6)


def weighted_estimate(particles: np.ndarray, weights: np.ndarray) -> Estimate:
    """:class:`Estimate` of poses (N, 3) with normalised weights (N,)."""
    p = np.asarray(particles, dtype=float).reshape(-1, 3)
    w = np.asarray(weights, dtype=float).reshape(-1)
    w = w / w.sum()
    yaw = math.atan2(float(w @ np.sin(p[:, 2])), float(w @ np.cos(p[:, 2])))
    mean = np.array([float(w @ p[:, 0]), float(w @ p[:, 1]), wrap_angle(yaw)])
    dev = p - mean
    dev[:, 2] = wrap_angle(dev[:, 2])
    cov = (dev * w[:, None]).T @ dev
    return Estimate(mean=mean, cov=0.5 * (cov + cov.T), n_eff=float(1.0 / np.dot(w, w)))
