"""The unscented transform of thesis (6.7)-(6.10) in a form that stays PSD at theta = 1e-3.

Weights (6.10), with ``lambda = (theta^2 - 1) n`` (kappa = 0):
``w_m0 = lambda/(n+lambda)``, ``w_c0 = w_m0 + 1 - theta^2 + beta``, ``w_k = 1/(2(n+lambda))``.
At the thesis's ``theta = 1e-3`` (notes 2.1, P32) ``w_m0 ~ -1e6`` and the textbook sums
``sum w (chi - mean)(chi - mean)^T`` cancel to ~1e-6 of their terms: they lose positive
definiteness and digits. Algebraically the same moments are (derived here; the identity only
uses ``sum_k w_m^[k] = 1``), with ``D_k = chi_k - chi_0`` and ``m = sum_{k>=1} w_k D_k``:

    mean = chi_0 + m
    cov  = sum_{k>=1} w_k D_k D_k^T + (beta - theta^2) m m^T
    cross(x, z) = sum_{k>=1} w_k Dx_k Dz_k^T + (beta - theta^2) m_x m_z^T

Every term is O(1), and for ``beta >= theta^2`` the covariance is a sum of PSD matrices, so it
is PSD by construction. :func:`robust_sqrt` (Cholesky of the symmetrized matrix, falling back
to an eigen-decomposition with clipped eigenvalues) supplies the sigma-point spread.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proxops.validation import InputError

__all__ = ["UnscentedWeights", "robust_sqrt", "sigma_points", "ut_moments"]


@dataclass(frozen=True)
class UnscentedWeights:
    """Scaled unscented-transform weights of thesis (6.10).

    Parameters
    ----------
    n : int
        State dimension.
    theta : float
        Spread (Wan & van der Merwe's alpha; thesis 1e-3).
    beta : float
        Prior-distribution parameter (thesis 2).
    kappa : float
        Secondary scaling (thesis 0, so ``lambda = (theta^2 - 1) n``).
    """

    n: int
    theta: float = 1e-3
    beta: float = 2.0
    kappa: float = 0.0

    def __post_init__(self) -> None:
        if self.n < 1:
            raise InputError("n", self.n, "must be >= 1")
        if not self.theta > 0:
            raise InputError("theta", self.theta, "must be > 0")
        if not self.n + self.lam > 0:
            raise InputError("theta/kappa", (self.theta, self.kappa), "need n + lambda > 0")

    @property
    def lam(self) -> float:
        return self.theta ** 2 * (self.n + self.kappa) - self.n

    @property
    def spread(self) -> float:
        """``sqrt(n + lambda)``: sigma points at ``mean +- spread * column of sqrt(P)``."""
        return float(np.sqrt(self.n + self.lam))

    @property
    def wm0(self) -> float:
        return self.lam / (self.n + self.lam)

    @property
    def wc0(self) -> float:
        return self.wm0 + 1.0 - self.theta ** 2 + self.beta

    @property
    def wi(self) -> float:
        return 1.0 / (2.0 * (self.n + self.lam))

    @property
    def tail(self) -> float:
        """The ``m m^T`` coefficient ``w_c0 - w_m0 - 1`` of the stable covariance form
        (``beta - theta^2`` for the weights (6.10); module docstring)."""
        return self.wc0 - self.wm0 - 1.0


def robust_sqrt(P: np.ndarray) -> tuple[np.ndarray, bool]:
    """A matrix square root ``S`` with ``S S^T = P`` (lower Cholesky of the symmetrized
    matrix); if that fails, ``V sqrt(max(d, eps d_max))`` from the eigen-decomposition.
    Returns ``(S, repaired)``."""
    Ps = 0.5 * (P + P.T)
    try:
        return np.linalg.cholesky(Ps), False
    except np.linalg.LinAlgError:
        d, V = np.linalg.eigh(Ps)
        dmax = max(float(d.max()), 1e-300)
        d = np.maximum(d, 1e-14 * dmax)
        return V * np.sqrt(d), True


def sigma_points(x: np.ndarray, P: np.ndarray, w: UnscentedWeights
                 ) -> tuple[np.ndarray, bool]:
    """The 2n+1 sigma points (rows) ``x, x + c S_i, x - c S_i`` (thesis (6.7))."""
    S, repaired = robust_sqrt(P)
    cS = w.spread * S.T
    X = np.empty((2 * w.n + 1, w.n))
    X[0] = x
    X[1:w.n + 1] = x + cS
    X[w.n + 1:] = x - cS
    return X, repaired


def ut_moments(Y: np.ndarray, w: UnscentedWeights, Z: np.ndarray | None = None):
    """Mean and covariance of transformed sigma points ``Y`` (rows), and with ``Z`` also the
    mean of ``Z`` and the cross-covariance ``cov(Y, Z)``, in the stable form of the module
    docstring."""
    DY = Y[1:] - Y[0]
    mY = w.wi * DY.sum(axis=0)
    P = w.wi * (DY.T @ DY) + w.tail * np.outer(mY, mY)
    if Z is None:
        return Y[0] + mY, P
    DZ = Z[1:] - Z[0]
    mZ = w.wi * DZ.sum(axis=0)
    Pzz = w.wi * (DZ.T @ DZ) + w.tail * np.outer(mZ, mZ)
    Pyz = w.wi * (DY.T @ DZ) + w.tail * np.outer(mY, mZ)
    return Y[0] + mY, P, Z[0] + mZ, Pzz, Pyz
