"""On-line exponentially weighted estimate of an additive disturbance (thesis Sec. 4.4.2).

The measured disturbances ``dx_1 .. dx_k`` (thesis (4.48): measured state minus the one-step
nominal prediction) are summarised by the exponentially weighted mean and covariance (4.49)::

    m_k = sum_i w_i dx_i / sum_i w_i,  Sigma_k = sum_i w_i (dx_i - m_k)(.)^T / sum_i w_i,
    w_i = exp(-lambda (k - i))

computed recursively with ``S_k = e^-lambda S_{k-1} + 1`` (notes 7.3; the printed ``kappa_k``
of (4.50) is ``e^-lambda S_k`` and the factor cancels, so the mean recursion as printed is the
batch mean exactly). The covariance recursion (4.51) as printed omits the mean-shift term;
``covariance="thesis"`` (the default, for reproduction) uses it as printed and
``covariance="exact"`` adds ``e^-lambda S_{k-1} (m_{k-1} - m_k)(.)^T``, which equals the batch
(4.49). The prior ``(m_0, Sigma_0)`` enters with weight ``prior_weight`` (``S_0``); the thesis
form has ``S_0 = 0`` so the prior is forgotten at ``k = 1`` (notes 7.3).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from proxops.validation import InputError, require_choice, require_finite

__all__ = ["ExpWeightedDisturbanceEstimator", "batch_statistics"]


class ExpWeightedDisturbanceEstimator:
    """Recursive exponentially weighted mean and covariance of ``dim``-vectors."""

    def __init__(self, forgetting: float = 0.25, dim: int = 6,
                 prior_mean: ArrayLike | None = None, prior_cov: ArrayLike | None = None,
                 covariance: str = "thesis", prior_weight: float = 0.0) -> None:
        lam = float(require_finite("forgetting", forgetting))
        if lam < 0:
            raise InputError("forgetting", forgetting, "lambda must be >= 0")
        if prior_weight < 0:
            raise InputError("prior_weight", prior_weight, "must be >= 0")
        self.decay = float(np.exp(-lam))
        self.covariance = require_choice("covariance", covariance, ("thesis", "exact"))
        self.mean = (np.zeros(dim) if prior_mean is None
                     else require_finite("prior_mean", prior_mean).reshape(dim).copy())
        self.cov = (np.zeros((dim, dim)) if prior_cov is None
                    else require_finite("prior_cov", prior_cov).reshape(dim, dim).copy())
        self.weight = float(prior_weight)
        self.count = 0

    def update(self, dx: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Add one measured disturbance; returns ``(mean, cov)`` (copies)."""
        d = np.asarray(dx, float)
        old_w = self.decay * self.weight
        w = old_w + 1.0
        m_new = (old_w * self.mean + d) / w
        e = d - m_new
        cov = old_w * self.cov + np.outer(e, e)
        if self.covariance == "exact":
            s = self.mean - m_new
            cov += old_w * np.outer(s, s)
        self.cov = cov / w
        self.mean = m_new
        self.weight = w
        self.count += 1
        return self.mean.copy(), self.cov.copy()


def batch_statistics(samples: ArrayLike, forgetting: float) -> tuple[np.ndarray, np.ndarray]:
    """The batch form (4.49) for samples ``dx_1 .. dx_k`` (rows)."""
    x = np.atleast_2d(np.asarray(samples, float))
    k = x.shape[0]
    w = np.exp(-float(forgetting) * (k - np.arange(1, k + 1)))
    m = w @ x / w.sum()
    e = x - m
    return m, (w[:, None] * e).T @ e / w.sum()
