"""Robust Gauss-Newton (Levenberg-Marquardt damped, Huber-weighted) for small models.

Model fits here have 2 or 3 parameters and a few hundred residuals. ``model(theta)``
returns the residuals (N,) and their analytic Jacobian (N, k) at a parameter vector.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Tuple

import numpy as np

MAD_TO_SIGMA = 1.4826  # median absolute deviation -> std dev for Gaussian residuals
MIN_DAMPING = 1e-9  # lower bound of the Levenberg-Marquardt damping (unitless)
DAMPING_FACTOR = 10.0  # damping divided by this after a good step, multiplied after a bad one
RIDGE = 1e-12  # added to diagonals so a flat direction (e.g. no miss rays) stays invertible
MAX_REJECTIONS = 2  # consecutive rejected steps that end the fit (at a kink of the model)


@dataclass(frozen=True)
class FitParams:
    iterations: int = 8  # most Gauss-Newton steps
    huber_k: float = 2.0  # Huber threshold in robust standard deviations
    min_sigma: float = 0.002  # floor on the robust residual scale (residual units, m)
    damping: float = 1e-3  # initial Levenberg-Marquardt damping, relative to diag(J^T W J)
    tolerance: float = 1e-4  # stop when the step norm falls below this (parameter units)


@dataclass
class FitResult:
    """``theta`` (k,) best parameters; ``covariance`` (k, k) from sigma^2 (J^T W J)^-1;
    ``sigma`` robust residual scale; ``inliers`` bool (N,) with |r| <= huber_k * sigma;
    ``cost`` median |r| at ``theta`` (for comparing fits of the same data)."""
    theta: np.ndarray
    covariance: np.ndarray
    sigma: float
    inliers: np.ndarray
    cost: float


def _robust_scale(r: np.ndarray, floor: float) -> float:
    return max(MAD_TO_SIGMA * float(np.median(np.abs(r - np.median(r)))), floor)


def _huber_weights(r: np.ndarray, threshold: float) -> np.ndarray:
    a = np.abs(r)
    w = np.ones_like(a)
    big = a > threshold
    w[big] = threshold / a[big]
    return w


def _huber_loss(r: np.ndarray, threshold: float) -> float:
    a = np.abs(r)
    return float(np.sum(np.where(a <= threshold, 0.5 * a * a, threshold * (a - 0.5 * threshold))))


def robust_fit(model: Callable[[np.ndarray], Tuple[np.ndarray, np.ndarray]],
               theta0: np.ndarray, params: FitParams) -> FitResult:
    """Minimise the Huber loss of ``model``'s residuals, starting at ``theta0``.

    The residual scale (robust std dev) is re-estimated after every accepted step; a
    step is accepted only when it lowers the loss at the current scale, otherwise the
    damping grows tenfold.
    """
    theta = np.asarray(theta0, dtype=float).copy()
    k = theta.size
    lam = params.damping
    r, J = model(theta)
    thr = params.huber_k * _robust_scale(r, params.min_sigma)
    loss = _huber_loss(r, thr)
    rejected = 0
    for _ in range(params.iterations):
        w = _huber_weights(r, thr)
        JW = J.T * w
        A = JW @ J
        g = JW @ r
        try:
            delta = -np.linalg.solve(A + lam * np.diag(np.diag(A) + RIDGE), g)
        except np.linalg.LinAlgError:
            break
        if not np.all(np.isfinite(delta)) or np.linalg.norm(delta) < params.tolerance:
            break
        cand = theta + delta
        r_c, J_c = model(cand)
        if _huber_loss(r_c, thr) < loss:
            theta, r, J = cand, r_c, J_c
            lam = max(lam / DAMPING_FACTOR, MIN_DAMPING)
            rejected = 0
            thr = params.huber_k * _robust_scale(r, params.min_sigma)
            loss = _huber_loss(r, thr)
        else:
            lam *= DAMPING_FACTOR
            rejected += 1
            if rejected >= MAX_REJECTIONS:
                break
    sigma = thr / params.huber_k
    w = _huber_weights(r, thr)
    A = (J.T * w) @ J
    try:
        cov = sigma ** 2 * np.linalg.inv(A + RIDGE * np.eye(k))
    except np.linalg.LinAlgError:
        cov = np.full((k, k), np.inf)
    return FitResult(theta, cov, sigma, np.abs(r) <= thr, float(np.median(np.abs(r))))
