"""Unscented Kalman filter, plain numpy: the readable reference path.

Scaled sigma points (Van der Merwe: ``alpha``, ``beta``, ``kappa``) as an object with
weights, a predict step through any ``fx(x) -> x_next`` and an update for a linear
measurement ``z = H x + v`` (here ``H`` picks the 8 measured states, docs/method.md section 1).
For a linear ``H`` the unscented transform of the measurement is exact, so the update is
written in closed form; it equals filterpy's sigma-point update to rounding (tested).

Steps return new values (:class:`Estimate`, :class:`Update`) and never mutate their
inputs. Covariances are kept symmetric, and a factorisation that fails (loss of positive
definiteness) is repaired: first jitter on the diagonal, then eigenvalue clipping. Each
repair is counted and reported in the results. The compiled kernels in
:mod:`fdd_harness.estimation.kernels` implement the same steps and are tested against this module.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

JITTER_STEPS = (1e-12, 1e-9, 1e-6)  # relative to mean diagonal
EIG_FLOOR = 1e-12  # relative to the largest eigenvalue


@dataclass(frozen=True)
class SigmaPoints:
    """Van der Merwe's scaled sigma points for an ``n``-state filter."""

    n: int
    alpha: float = 1e-3
    beta: float = 2.0
    kappa: float = 0.0

    def __post_init__(self) -> None:
        if self.n < 1:
            raise ValueError(f"n = {self.n}: expected at least one state")
        if not self.alpha > 0:
            raise ValueError(f"alpha = {self.alpha}: expected > 0")
        if self.n + self.lam <= 0:
            raise ValueError(f"n + lambda = {self.n + self.lam}: expected > 0 (raise kappa)")

    @property
    def lam(self) -> float:
        return self.alpha**2 * (self.n + self.kappa) - self.n

    @property
    def num(self) -> int:
        return 2 * self.n + 1

    @property
    def Wm(self) -> np.ndarray:
        w = np.full(self.num, 0.5 / (self.n + self.lam))
        w[0] = self.lam / (self.n + self.lam)
        return w

    @property
    def Wc(self) -> np.ndarray:
        w = self.Wm.copy()
        w[0] += 1.0 - self.alpha**2 + self.beta
        return w

    def points(self, x: np.ndarray, chol_lower: np.ndarray) -> np.ndarray:
        """Sigma points (rows) from a mean and a lower Cholesky factor of P."""
        u = math.sqrt(self.n + self.lam) * chol_lower.T  # rows: scaled factor columns
        return np.vstack([x, x + u, x - u])


@dataclass(frozen=True)
class Estimate:
    """A Gaussian state estimate."""

    x: np.ndarray
    P: np.ndarray


@dataclass(frozen=True)
class Update:
    """The posterior and what the classifier needs from one measurement update."""

    estimate: Estimate
    residual: np.ndarray  # z - predicted measurement mean
    S: np.ndarray  # innovation covariance
    mahalanobis_sq: float  # r' S^-1 r
    log_det_S: float
    log_likelihood: float  # full Gaussian log density of the residual
    repairs: int


def symmetrize(P: np.ndarray) -> np.ndarray:
    return 0.5 * (P + P.T)


def robust_cholesky(P: np.ndarray) -> tuple[np.ndarray, int]:
    """Lower Cholesky factor of ``P``, repaired if needed; returns ``(L, repairs)``.

    Tries plain Cholesky, then added diagonal jitter (1e-12, 1e-9, 1e-6 of the mean
    diagonal), then eigenvalue clipping. Never returns NaN for finite input; raises
    ``FloatingPointError`` for non-finite input.
    """
    if not np.all(np.isfinite(P)):
        raise FloatingPointError("covariance has non-finite entries")
    try:
        return np.linalg.cholesky(P), 0
    except np.linalg.LinAlgError:
        pass
    scale = max(float(np.mean(np.abs(np.diag(P)))), 1e-300)
    eye = np.eye(len(P))
    for rel in JITTER_STEPS:
        try:
            return np.linalg.cholesky(P + rel * scale * eye), 1
        except np.linalg.LinAlgError:
            continue
    vals, vecs = np.linalg.eigh(symmetrize(P))
    floor = max(float(vals.max()), scale) * EIG_FLOOR
    fixed = (vecs * np.maximum(vals, floor)) @ vecs.T
    return np.linalg.cholesky(symmetrize(fixed) + floor * eye), 1


def predict(est: Estimate, fx: Callable[[np.ndarray], np.ndarray], Q: np.ndarray,
            sp: SigmaPoints) -> tuple[Estimate, int]:
    """Propagate sigma points through ``fx``; returns the prior and the repair count."""
    if est.x.shape != (sp.n,) or est.P.shape != (sp.n, sp.n) or Q.shape != (sp.n, sp.n):
        raise ValueError(f"expected x ({sp.n},), P and Q ({sp.n}, {sp.n}); got "
                         f"{est.x.shape}, {est.P.shape}, {Q.shape}")
    L, repairs = robust_cholesky(est.P)
    sig = sp.points(est.x, L)
    prop = np.array([fx(s) for s in sig])
    x = sp.Wm @ prop
    d = prop - x
    P = symmetrize(d.T @ (sp.Wc[:, None] * d) + Q)
    return Estimate(x, P), repairs


def update(prior: Estimate, z: np.ndarray, R: np.ndarray, m: int) -> Update:
    """Measurement update for ``z = x[:m] + v``, ``v ~ N(0, R)``."""
    if z.shape != (m,) or R.shape != (m, m):
        raise ValueError(f"expected z ({m},) and R ({m}, {m}); got {z.shape}, {R.shape}")
    x, P = prior.x, prior.P
    S = symmetrize(P[:m, :m] + R)
    Ls, repairs = robust_cholesky(S)
    r = z - x[:m]
    Pxz = P[:, :m]
    # K = Pxz S^-1, via the factor of S
    K = np.linalg.solve(Ls.T, np.linalg.solve(Ls, Pxz.T)).T
    y = np.linalg.solve(Ls, r)
    maha = float(y @ y)
    log_det = 2.0 * float(np.sum(np.log(np.diag(Ls))))
    loglik = -0.5 * (maha + log_det + m * math.log(2.0 * math.pi))
    x_new = x + K @ r
    P_new = symmetrize(P - K @ S @ K.T)
    return Update(Estimate(x_new, P_new), r, S, maha, log_det, loglik, repairs)
