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

__all__ = ["CONSTELLATIONS", "RELEVANT", "fuse_inverse_variance", "gravity_convergence"]

# thesis Sec. 6.5.4 (notes 4.9): satellite k takes the k-th radius [km] and inclination [deg]
CONSTELLATIONS: dict[int, tuple[tuple[float, ...], tuple[float, ...]]] = {
    3: ((34.0, 36.0, 38.0), (45.0, 90.0, 135.0)),
    6: ((31.0, 33.0, 35.0, 37.0, 39.0, 41.0), (15.0, 45.0, 75.0, 105.0, 135.0, 165.0)),
    9: ((28.0, 30.0, 32.0, 34.0, 36.0, 38.0, 40.0, 42.0, 44.0),
        (18.0, 36.0, 54.0, 72.0, 90.0, 108.0, 126.0, 144.0, 162.0)),
}

# the thesis's relevant coefficients of Tables 6.14-6.16 (|C|, |S| > 2e-3; notes 1.4)
RELEVANT = ("C20", "C22", "S22", "C31", "C33", "S31", "S33", "C40", "C42", "C44", "S42", "S44")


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


def gravity_convergence(t: np.ndarray, estimates: np.ndarray, truth: np.ndarray,
                        names: list[str], threshold: float = 0.2,
                        relevant: tuple[str, ...] = RELEVANT) -> dict[str, dict]:
    """Final relative errors and convergence times of notes 4.2 ((6.65)-(6.66)).

    Parameters
    ----------
    t : (n_t,) sample times [s]
    estimates : (n_t, n_coef) coefficient estimates at ``t``
    truth : (n_coef,) true coefficients
    names : coefficient names (``"C20"`` ...) in the column order
    threshold : |δ| bound of the convergence time (0.2 = 20 %)
    relevant : names reported

    Returns
    -------
    ``{"final_error_pct": {name: |δ(t_f)| [%]}, "convergence_time_h": {name: t [h] or None}}``
    with t the first sample time after which |δ| <= threshold holds to the end (None = "no").
    """
    t = np.asarray(t, float)
    est = np.asarray(estimates, float)
    truth = np.asarray(truth, float)
    if est.ndim != 2 or est.shape != (t.size, truth.size) or len(names) != truth.size:
        raise InputError("estimates", est.shape,
                         f"must be (n_t, n_coef) = ({t.size}, {truth.size}) with one name each")
    delta = np.abs((est - truth) / truth)  # (6.65) with the absolute value (notes 4.2)
    final, conv = {}, {}
    for k, name in enumerate(names):
        if name not in relevant:
            continue
        final[name] = float(100.0 * delta[-1, k])
        bad = np.nonzero(delta[:, k] > threshold)[0]  # (6.66): last violation + 1
        if bad.size == 0:
            conv[name] = float(t[0] / 3600.0)
        elif bad[-1] == t.size - 1:
            conv[name] = None
        else:
            conv[name] = float(t[bad[-1] + 1] / 3600.0)
    return {"final_error_pct": final, "convergence_time_h": conv}
