"""Constellation gravity fusion (thesis eqs. (6.56)-(6.57), notes ch. 6 Sec. 3.8).

Every orbit-MPC period the satellites' estimates of each coefficient are fused by
inverse-variance weighting, ``Ĉ = Σ_ι w_ι Ĉ_ι`` with ``w_ι = σ_ι^-2 / Σ σ^-2`` (σ the 1-σ from
the diagonal of each satellite's orbit-filter covariance); the fused means replace every
satellite's estimates, and the covariances are left untouched (thesis: cross-correlations
and positive definiteness).
"""

from __future__ import annotations

import numpy as np

from proxops.validation import InputError

__all__ = ["fuse_inverse_variance"]


def fuse_inverse_variance(means: np.ndarray, sigmas: np.ndarray) -> np.ndarray:
    """Fused coefficient vector from the satellites' estimates.

    Parameters
    ----------
    means : (n_sat, n_coef) estimates, one row per satellite
    sigmas : (n_sat, n_coef) their 1-σ (positive)

    Returns
    -------
    (n_coef,) fused means (6.56)-(6.57)
    """
    means = np.asarray(means, float)
    sigmas = np.asarray(sigmas, float)
    if means.ndim != 2 or sigmas.shape != means.shape:
        raise InputError("sigmas", sigmas.shape, f"must match means {means.shape} (n_sat, n)")
    if not np.all(np.isfinite(sigmas)) or np.any(sigmas <= 0):
        raise InputError("sigmas", sigmas, "1-sigma values must be finite and > 0")
    w = sigmas**-2.0
    return (w * means).sum(axis=0) / w.sum(axis=0)
