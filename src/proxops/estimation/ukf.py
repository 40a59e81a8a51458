"""Unscented Kalman filter with the thesis's adaptive process noise (Algorithm 4, notes 2.2).

One step (thesis steps 2-10)::

    1  (y, P) = UT(y0, P0, f)                 propagate the sigma points
    2  P += Q                                 Q = Sigma_f, the adapted process noise
    3  (z', Pzz) = UT(y, P, g)                sigma points regenerated from (y, P)
    4  Pzz += R                               R = Sigma_z, from the sensor datasheet
    5  H = cov(y, z')                         cross-covariance, same sigma points as 3
    6  K = H Pzz^-1
    7  y += K (z - z');  P -= H K^T           [FIX] the PDF prints P (I - H K^T) (notes P2)
    8  w = K (z - z')                         the state correction
    9  Q = (1 - eta) w w^T + eta Q            fading factor eta (Akhlaghi et al. 2017)

The process and measurement functions act on all sigma points at once (rows of a matrix),
so compiled batch functions make a step cheap; the moments use the stable forms of
:mod:`proxops.estimation.unscented`. Without a measurement only steps 1-2 run and Q is kept.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from proxops.estimation.unscented import UnscentedWeights, sigma_points, ut_moments
from proxops.validation import InputError

__all__ = ["UnscentedKalmanFilter", "require_covariance"]


def require_covariance(field: str, P: np.ndarray, n: int) -> np.ndarray:
    """``P`` as a symmetric positive-definite (n, n) float array, else :class:`InputError`."""
    P = np.asarray(P, dtype=float)
    if P.shape != (n, n):
        raise InputError(field, P.shape, f"must have shape ({n}, {n})")
    if not np.all(np.isfinite(P)):
        raise InputError(field, "non-finite entries", "must be finite")
    if np.abs(P - P.T).max() > 1e-9 * max(np.abs(P).max(), 1e-300):
        raise InputError(field, "asymmetric", "must be symmetric")
    try:
        np.linalg.cholesky(0.5 * (P + P.T))
    except np.linalg.LinAlgError:
        d = np.linalg.eigvalsh(0.5 * (P + P.T)).min()
        raise InputError(field, f"min eigenvalue {d:.3e}", "must be positive definite") from None
    return 0.5 * (P + P.T)


class UnscentedKalmanFilter:
    """Generic UKF with adaptive process noise (thesis Algorithm 4).

    Parameters
    ----------
    x0 : ndarray (n,)
        Initial mean.
    P0 : ndarray (n, n)
        Initial covariance (symmetric positive definite).
    Q0 : ndarray (n, n)
        Initial process noise ``Sigma_f`` (symmetric positive semi-definite).
    theta, beta, kappa : float
        Unscented weights (thesis: 1e-3, 2, 0).
    eta : float
        Fading factor of the process-noise adaptation (thesis 0.98); ``eta = 1`` keeps Q fixed.
    adapt : ndarray of bool (n,) or None
        States whose process noise step 9 adapts: entry ``Q[i, j]`` is adapted when both
        ``adapt[i]`` and ``adapt[j]`` are set and keeps its ``Q0`` value otherwise. None
        (default): all of them, the thesis's Algorithm 4.
    """

    def __init__(self, x0: np.ndarray, P0: np.ndarray, Q0: np.ndarray, theta: float = 1e-3,
                 beta: float = 2.0, kappa: float = 0.0, eta: float = 0.98,
                 adapt: np.ndarray | None = None) -> None:
        x0 = np.asarray(x0, dtype=float)
        if x0.ndim != 1 or not np.all(np.isfinite(x0)):
            raise InputError("x0", x0, "must be a finite vector")
        n = x0.shape[0]
        self.x = x0.copy()
        self.P = require_covariance("P0", P0, n)
        Q0 = np.asarray(Q0, dtype=float)
        if Q0.shape != (n, n) or not np.all(np.isfinite(Q0)):
            raise InputError("Q0", Q0.shape, f"must be a finite ({n}, {n}) matrix")
        if np.linalg.eigvalsh(0.5 * (Q0 + Q0.T)).min() < -1e-12 * max(np.abs(Q0).max(), 1e-300):
            raise InputError("Q0", "negative eigenvalue", "must be positive semi-definite")
        self.Q = 0.5 * (Q0 + Q0.T)
        if not 0.0 <= eta <= 1.0:
            raise InputError("eta", eta, "must be in [0, 1]")
        self.eta = float(eta)
        if adapt is None:
            adapt = np.ones(n, dtype=bool)
        adapt = np.asarray(adapt)
        if adapt.shape != (n,) or adapt.dtype != bool:
            raise InputError("adapt", adapt, f"must be a boolean vector of length {n}")
        self.adapt = adapt.copy()
        self.weights = UnscentedWeights(n, theta, beta, kappa)
        self.n = n
        self.repairs = 0
        """Number of covariance square roots that needed the eigenvalue repair."""
        self.innovation: np.ndarray | None = None
        """``z - z'`` of the last update (the prior residual)."""
        self.innovation_cov: np.ndarray | None = None

    def _points(self) -> np.ndarray:
        X, repaired = sigma_points(self.x, self.P, self.weights)
        self.repairs += repaired
        return X

    def predict(self, f: Callable[..., np.ndarray], *args) -> None:
        """Steps 1-2: ``x, P <- UT(f)`` and ``P += Q``; ``f(X, *args)`` maps sigma-point rows."""
        Y = f(self._points(), *args)
        self.x, P = ut_moments(Y, self.weights)
        self.P = P + self.Q

    def update(self, z: np.ndarray, g: Callable[..., np.ndarray], R: np.ndarray, *args,
               residual: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None) -> None:
        """Steps 3-9 with the measurement ``z`` (m,), ``g(X, *args)`` -> (2n+1, m) and the
        measurement noise ``R`` (m, m). ``residual(z, z_pred)`` may replace ``z - z_pred``
        (angles, MRP sets)."""
        z = np.asarray(z, dtype=float)
        if not np.all(np.isfinite(z)):
            raise InputError("z", z, "measurement must be finite (no NaN/inf)")
        X = self._points()
        Z = g(X, *args)
        if Z.shape != (X.shape[0], z.shape[0]):
            raise InputError("g(X)", Z.shape, f"must be ({X.shape[0]}, {z.shape[0]})")
        _, _, zp, Pzz, Pxz = ut_moments(X, self.weights, Z)
        Pzz = Pzz + R
        K = np.linalg.solve(Pzz, Pxz.T).T          # step 6, Pzz symmetric
        nu = (z - zp) if residual is None else residual(z, zp)
        corr = K @ nu                              # step 8
        self.x = self.x + corr                     # step 7
        P = self.P - Pxz @ K.T                     # step 7 [FIX] (notes P2)
        self.P = 0.5 * (P + P.T)
        Qn = (1.0 - self.eta) * np.outer(corr, corr) + self.eta * self.Q      # step 9
        keep = ~np.outer(self.adapt, self.adapt)   # entries outside the adapted block
        Qn[keep] = self.Q[keep]
        self.Q = Qn
        self.innovation = nu
        self.innovation_cov = Pzz
