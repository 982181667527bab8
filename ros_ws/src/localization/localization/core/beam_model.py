"""Beam-based LiDAR measurement model: log-likelihood of a scan for each particle.

Pure numpy. For each beam, with the particle's expected range ``e`` (from
:func:`~localization.core.world_map.expected_ranges`, +inf where nothing is within the
cast range) and the measured range ``z``:

finite ``z``, a density (1/m) mixture
    p(z) = z_hit  N(z; e, sigma_hit)                        (a hit, sensor noise)
         + z_short lambda exp(-lambda z) / (1 - exp(-lambda e)),  z < e
                                                            (an unmapped or moved
                                                             object in front)
         + z_rand / range_max                               (anything else)

``z`` = +inf (no return), a probability
    P(inf) = z_max                                          (a lost return)
           + z_hit P(e + noise > range_max)                 (the surface is beyond reach)

so a no-return where nothing is expected within range is likely, and a no-return where
a surface is expected is explained by z_max. Because the two kinds of beam are scored
in different units, only ratios between particles are meaningful: every beam's
likelihood is divided by a constant common to all particles (the hit density's peak
1 / (sigma_hit sqrt(2 pi)) for finite beams), which leaves the posterior unchanged.
Beams measured NaN, negative or -inf are ignored.

Moved objects: ``e_static`` is the expected range in the map without its movable objects
(cubes). On a beam whose first mapped surface is a cube (``e_static`` != ``e``) the beam's
probability is ``[(1 - p_moved) p(z | e) + p_moved p(z | e_static)] / max(p_moved,
1 - p_moved)``: the cube is there, or it has been pushed away and the beam reaches (or
stops short of) what lies behind it; the division makes the better-weighted hypothesis
score like a plain beam, so being near a mapped cube costs a particle nothing.

Adjacent beams' errors are correlated (map error, pose-dependent slip), so the summed
log-likelihood is multiplied by ``beam_exponent`` (a tempering in (0, 1]).

Pure-Gaussian mode (z_short = z_max = z_rand = 0): the seed report's model,
log_w = -0.5 sum((z - e)^2) / sigma_hit^2 (times beam_exponent), where +inf on either
side and expected ranges beyond ``range_max`` are taken as ``range_max``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

CAST_MARGIN_SIGMAS = 4.0  # expected ranges are cast this many sigma_hit past range_max
# Abramowitz & Stegun 7.1.26 rational approximation of erfc (|error| <= 1.5e-7).
_AS_P = 0.3275911
_AS_A = (0.254829592, -0.284496736, 1.421413741, -1.453152027, 1.061405429)
_SQRT_2 = math.sqrt(2.0)
_SQRT_2PI = math.sqrt(2.0 * math.pi)
_TINY = np.finfo(float).tiny  # floor on a beam's likelihood before the log


def erfc(x: np.ndarray) -> np.ndarray:
    """Complementary error function, elementwise (|error| <= 1.5e-7); +-inf allowed."""
    x = np.asarray(x, dtype=float)
    ax = np.abs(x)
    t = 1.0 / (1.0 + _AS_P * ax)
    poly = t * (_AS_A[0] + t * (_AS_A[1] + t * (_AS_A[2] + t * (_AS_A[3] + t * _AS_A[4]))))
    pos = poly * np.exp(-ax * ax)
    return np.where(x >= 0.0, pos, 2.0 - pos)


@dataclass
class BeamModel:
    """Mixture weights (only their ratios matter) and shape parameters of the model.

    Defaults (the node's, tuned in the localization benchmark) suit the simulated 36-beam
    LiDAR (noise 0.02 m, 5 m) with a map whose cubes may have been pushed (``p_moved``).
    """
    z_hit: float = 0.8
    z_short: float = 0.1
    z_max: float = 0.05
    z_rand: float = 0.05
    sigma_hit: float = 0.025  # m, std of a hit around the expected range
    lambda_short: float = 1.0  # 1/m, decay of the short-reading density
    range_max: float = 5.0  # m, the sensor's maximum range
    beam_exponent: float = 1.0  # tempering of the summed log-likelihood, in (0, 1]
    p_moved: float = 0.5  # probability that a mapped movable object is no longer there

    def __post_init__(self) -> None:
        for name in ("z_hit", "z_short", "z_max", "z_rand"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"BeamModel.{name} must be finite and >= 0, got {value!r}")
        if self.z_hit + self.z_short + self.z_max + self.z_rand <= 0.0:
            raise ValueError("BeamModel: the mixture weights must not all be 0")
        for name in ("sigma_hit", "lambda_short", "range_max"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"BeamModel.{name} must be finite and > 0, got {value!r}")
        if not (0.0 <= self.p_moved <= 1.0):
            raise ValueError(f"BeamModel.p_moved must be in [0, 1], got {self.p_moved!r}")
        if not (0.0 < self.beam_exponent <= 1.0):
            raise ValueError(f"BeamModel.beam_exponent must be in (0, 1], got {self.beam_exponent!r}")

    @classmethod
    def pure_gaussian(cls, sigma_hit: float, range_max: float,
                      beam_exponent: float = 1.0) -> "BeamModel":
        """The seed report's model: Gaussian only, inf read as range_max."""
        return cls(z_hit=1.0, z_short=0.0, z_max=0.0, z_rand=0.0, sigma_hit=sigma_hit,
                   range_max=range_max, beam_exponent=beam_exponent, p_moved=0.0)

    @property
    def _moved_norm(self) -> float:
        """Scale of the two-hypothesis hit term on beams that meet a movable object: the
        better-weighted hypothesis scores like a plain hit, so being near a mapped cube
        costs a particle nothing (with p_moved 0.5 the term is about the better fit)."""
        return max(self.p_moved, 1.0 - self.p_moved)

    @property
    def is_pure_gaussian(self) -> bool:
        return self.z_short == 0.0 and self.z_max == 0.0 and self.z_rand == 0.0

    @property
    def cast_range(self) -> float:
        """Range (m) to cast expected ranges to: past range_max by CAST_MARGIN_SIGMAS
        sigma_hit, so a surface just beyond reach still scores a near-max reading."""
        return self.range_max + CAST_MARGIN_SIGMAS * self.sigma_hit

    def log_likelihood(self, expected: np.ndarray, measured: np.ndarray,
                       expected_static: Optional[np.ndarray] = None) -> np.ndarray:
        """(N,) log-likelihood (up to a constant shared by all particles) of the scan
        ``measured`` (B,) m for particles whose expected ranges are ``expected`` (N, B)
        m (+inf: nothing within the cast range), and ``expected_static`` (N, B) without
        the movable objects (None: the same as ``expected``). 0 for every particle when
        no beam is valid."""
        e = np.asarray(expected, dtype=float)
        es = None if expected_static is None or self.p_moved == 0.0 else np.asarray(expected_static, dtype=float)
        z = np.asarray(measured, dtype=float).reshape(-1)
        if e.ndim != 2 or e.shape[1] != z.shape[0]:
            raise ValueError(f"expected has shape {e.shape}, measured has {z.shape}: "
                             "need (N, B) and (B,)")
        valid = z >= 0.0  # drops NaN, negative and -inf beams
        if not valid.all():
            z, e = z[valid], e[:, valid]
            es = None if es is None else es[:, valid]
        if z.size == 0:
            return np.zeros(e.shape[0])
        if self.is_pure_gaussian:
            err = np.minimum(z, self.range_max) - np.minimum(e, self.range_max)
            return (-0.5 * self.beam_exponent / self.sigma_hit ** 2) * np.einsum(
                "nb,nb->n", err, err)
        finite = np.isfinite(z)
        total = np.zeros(e.shape[0])
        if finite.any():
            pick = (lambda a: a) if finite.all() else (lambda a: a[:, finite])
            total += self._finite_terms(pick(e), z[finite], None if es is None else pick(es))
        if not finite.all():
            pick = (lambda a: a) if not finite.any() else (lambda a: a[:, ~finite])
            total += self._no_return_terms(pick(e), None if es is None else pick(es))
        return self.beam_exponent * total

    def _finite_terms(self, e: np.ndarray, z: np.ndarray, es: Optional[np.ndarray]) -> np.ndarray:
        """(N,) summed log of the finite beams' densities, scaled by sigma sqrt(2 pi)."""
        lik = self._finite_density(e, z)
        if es is not None:
            moved = es != e  # beams whose first mapped surface is a movable object
            if moved.any():
                both = (1.0 - self.p_moved) * lik + self.p_moved * self._finite_density(es, z)
                lik = np.where(moved, both / self._moved_norm, lik)
        return np.log(np.maximum(lik, _TINY)).sum(axis=1)

    def _finite_density(self, e: np.ndarray, z: np.ndarray) -> np.ndarray:
        """(N, B) mixture density of finite readings ``z`` for expected ranges ``e``,
        scaled by sigma sqrt(2 pi): hit + short + random."""
        scale = self.sigma_hit * _SQRT_2PI  # m, makes a perfect hit score z_hit
        err = (z - e) / self.sigma_hit  # inf expected -> -inf -> exp gives 0
        lik = self.z_hit * np.exp(-0.5 * err * err)
        if self.z_short > 0.0:
            lam = self.lambda_short
            with np.errstate(divide="ignore", invalid="ignore"):
                norm = -np.expm1(-lam * e)  # P(short reading < e); 1 for e = inf
                lik += np.where(z < e, (scale * self.z_short * lam) * np.exp(-lam * z) / norm, 0.0)
        return lik + scale * self.z_rand / self.range_max

    def _no_return_terms(self, e: np.ndarray, es: Optional[np.ndarray]) -> np.ndarray:
        """(N,) summed log-probability of the no-return beams."""
        beyond = 0.5 * erfc((self.range_max - e) / (self.sigma_hit * _SQRT_2))
        if es is not None:
            moved = (1.0 - self.p_moved) * beyond + self.p_moved * 0.5 * erfc(
                (self.range_max - es) / (self.sigma_hit * _SQRT_2))
            beyond = np.where(es != e, moved / self._moved_norm, beyond)
        p = self.z_max + self.z_hit * beyond
        return np.log(np.maximum(p, _TINY)).sum(axis=1)
