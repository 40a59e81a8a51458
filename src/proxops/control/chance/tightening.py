"""Chance-constraint tightening of the LOS rows (thesis Sec. 4.3.1, notes Sec. 4).

Each additive disturbance ``dx_i ~ N(m, Sigma)`` is confined to its own ellipsoid
``(dx_i - m)^T (alpha Sigma)^-1 (dx_i - m) <= 1`` with ``P(chi2_6 <= alpha) = p`` (4.16)-(4.19);
the worst case of row ``s`` over the ellipsoids is ``sqrt(a_s Phi(t, t_i) alpha Sigma
Phi(t, t_i)^T a_s^T)`` per disturbance (4.20)-(4.25). Corrections of notes 4.2 [FIX], form (a):

* per-disturbance rows ``g_i = a_s Phi(t, t_i)`` (the printed row of the summed STM does not
  represent the model (4.11));
* the prediction already contains the mean ``G_dx m``, so the tightening has no mean term
  (the literal (4.26) would count it twice);
* the sample ``t_{j,l}`` in ``(t_{j-1}, t_j]`` sees the disturbances ``i = 0..j-1``; the final
  sample also ``i = N`` (identity block).

    b_dx^s(t) = - sum_{i in I(t)} sqrt(alpha a_s Phi(t, t_i) Sigma Phi(t, t_i)^T a_s^T)

No inverse of ``Sigma`` is needed (a rank-deficient estimate is fine).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from scipy.stats import chi2

from proxops.validation import InputError

__all__ = ["ChanceTarget", "CompactRows", "chi2_level", "los_tightening"]


def chi2_level(p: float, dof: int = 6, thesis_rounding: bool = True) -> float:
    """``alpha`` with ``P(chi2_dof <= alpha) = p``; ``p`` must lie in (0, 1).

    ``thesis_rounding`` rounds to one decimal as the thesis does (p = 0.95 -> 12.6 instead of
    12.5916, ``chi2.cdf(12.6, 6) = 0.95015``).
    """
    try:
        pf = float(p)
    except (TypeError, ValueError) as exc:
        raise InputError("p", p, "must be a number in (0, 1)") from exc
    if not (np.isfinite(pf) and 0.0 < pf < 1.0):
        raise InputError("p", p, "must lie in (0, 1) (a probability)")
    a = float(chi2.ppf(pf, dof))
    return round(a, 1) if thesis_rounding else a


def los_tightening(rows: np.ndarray, mask: np.ndarray, sigma: np.ndarray, alpha: float,
                   form: str = "thesis", p: float = 0.95) -> np.ndarray:
    """``b_dx`` for every sample and LOS row.

    Parameters
    ----------
    rows : (n_samples, n_dist, n_rows, 6)
        ``a_s Phi(t_sample, t_i)`` for every sample and disturbance.
    mask : (n_samples, n_dist) bool
        Which disturbances act on each sample (the index set ``I(t)``).
    sigma : (6, 6)
        Disturbance covariance.
    alpha : float
        Chi-square level.
    form : {"thesis", "gaussian"}
        ``"thesis"``: the sum of per-disturbance worst cases above (the default, for
        reproduction). ``"gaussian"``: the exact single-row quantile of the Gaussian sum,
        ``Phi_N^-1(p) sqrt(sum_i a_s Phi_i Sigma Phi_i^T a_s^T)`` (notes 4.2, not in the
        thesis; far less conservative over long horizons).
    p : float
        Probability level of the ``"gaussian"`` form.

    Returns
    -------
    (n_samples, n_rows) array of ``b_dx <= 0`` [m].
    """
    flat = rows.reshape(-1, rows.shape[-1])
    q = np.einsum("ij,ij->i", flat @ sigma, flat).reshape(rows.shape[:3])
    if form == "gaussian":
        from scipy.stats import norm

        var = (np.maximum(q, 0.0) * mask[:, :, None]).sum(axis=1)
        return -float(norm.ppf(p)) * np.sqrt(var)
    if form != "thesis":
        raise InputError("form", form, "must be thesis or gaussian")
    w = np.sqrt(np.maximum(alpha * q, 0.0)) * mask[:, :, None]
    return -w.sum(axis=1)


@nb.njit(cache=True, fastmath=False)
def _tighten_compiled(flat: np.ndarray, starts: np.ndarray, n_rows: int, sigma: np.ndarray,
                      scale: float, gaussian: bool) -> np.ndarray:
    """``b_dx`` of :meth:`CompactRows.tightening` in one pass over the rows (compiled, 6
    state components).

    Per flat row ``f`` (pair ``(s, i)``, face ``r``): ``q = f Sigma f^T`` (4.25) as
    ``sum_a f_a (S_aa f_a + sum_{b>a} (S_ab + S_ba) f_b)`` (21 products; the same quadratic
    form for any ``Sigma``); ``"thesis"`` (4.26 corrected, notes 4.2 (a)): ``b_dx = -sum_i
    sqrt(scale q)`` with ``scale = alpha``; ``gaussian``: ``b_dx = -scale sqrt(sum_i q)`` with
    ``scale = Phi_N^-1(p)``. Negative ``q`` (rounding of a PSD ``Sigma``) count as 0.
    """
    n_s = starts.size
    out = np.zeros((n_s, n_rows))
    n_pairs = flat.shape[0] // n_rows
    w = np.empty(21)  # upper triangle, row by row: S_aa, then S_ab + S_ba for b > a
    t = 0
    for a in range(6):
        w[t] = sigma[a, a]
        t += 1
        for b in range(a + 1, 6):
            w[t] = sigma[a, b] + sigma[b, a]
            t += 1
    s00, s01, s02, s03, s04, s05 = w[0], w[1], w[2], w[3], w[4], w[5]
    s11, s12, s13, s14, s15 = w[6], w[7], w[8], w[9], w[10]
    s22, s23, s24, s25 = w[11], w[12], w[13], w[14]
    s33, s34, s35, s44, s45, s55 = w[15], w[16], w[17], w[18], w[19], w[20]
    for s in range(n_s):
        p_end = starts[s + 1] if s + 1 < n_s else n_pairs
        for pr in range(starts[s], p_end):
            for r in range(n_rows):
                j = pr * n_rows + r
                f0, f1, f2 = flat[j, 0], flat[j, 1], flat[j, 2]
                f3, f4, f5 = flat[j, 3], flat[j, 4], flat[j, 5]
                q = (f0 * (s00 * f0 + s01 * f1 + s02 * f2 + s03 * f3 + s04 * f4 + s05 * f5)
                     + f1 * (s11 * f1 + s12 * f2 + s13 * f3 + s14 * f4 + s15 * f5)
                     + f2 * (s22 * f2 + s23 * f3 + s24 * f4 + s25 * f5)
                     + f3 * (s33 * f3 + s34 * f4 + s35 * f5)
                     + f4 * (s44 * f4 + s45 * f5) + f5 * s55 * f5)
                if q > 0.0:
                    out[s, r] += q if gaussian else math.sqrt(scale * q)
    for s in range(n_s):
        for r in range(n_rows):
            out[s, r] = -scale * math.sqrt(out[s, r]) if gaussian else -out[s, r]
    return out


class CompactRows:
    """The active ``(sample, disturbance)`` pairs of a step's LOS rows, precomputed once per
    MPC step so that the per-step tightening touches only the pairs of the index set
    ``I(t)`` (about half of the dense ``(n_samples, n_dist)`` grid) in one matrix product.

    Parameters
    ----------
    rows : (n_samples, n_dist, n_rows, 6)
        ``a_s Phi(t_sample, t_i)``, as for :func:`los_tightening`.
    mask : (n_samples, n_dist) bool
        The index set ``I(t)``; every sample must see at least one disturbance.
    compiled : bool
        Compute :meth:`tightening` with the compiled one-pass kernel (:func:`_tighten_compiled`,
        no temporaries; ~2.5x less CPU, docs/BENCHMARKS.md) instead of numpy's matrix
        product, einsum and ``reduceat`` (rows of 6 state components only; other widths
        use numpy). The two agree to rounding (~1e-15 relative), not bit for bit.
    """

    def __init__(self, rows: np.ndarray, mask: np.ndarray, compiled: bool = False) -> None:
        n_s, _n_d, n_r, nx = rows.shape
        s_idx, i_idx = np.nonzero(mask)  # row-major: grouped by sample
        if np.unique(s_idx).size != n_s:
            raise InputError("mask", "a sample without disturbances",
                             "every sample must see at least one disturbance")
        self.flat = np.ascontiguousarray(rows[s_idx, i_idx].reshape(-1, nx))
        self.starts = np.searchsorted(s_idx, np.arange(n_s))
        self.n_rows = n_r
        self.compiled = bool(compiled)

    def tightening(self, sigma: np.ndarray, alpha: float, form: str = "thesis",
                   p: float = 0.95) -> np.ndarray:
        """The same ``b_dx`` as :func:`los_tightening` (same forms and arguments), shape
        ``(n_samples, n_rows)`` [m]."""
        f = self.flat
        if self.compiled and f.shape[1] == 6:
            if form not in ("thesis", "gaussian"):
                raise InputError("form", form, "must be thesis or gaussian")
            if form == "gaussian":
                from scipy.stats import norm

                return _tighten_compiled(f, self.starts, self.n_rows,
                                         np.ascontiguousarray(sigma, dtype=float),
                                         float(norm.ppf(p)), True)
            return _tighten_compiled(f, self.starts, self.n_rows,
                                     np.ascontiguousarray(sigma, dtype=float), float(alpha),
                                     False)
        # (4.25) per pair and row: q = a_s Phi_i Sigma Phi_i^T a_s^T
        q = np.einsum("ij,ij->i", f @ sigma, f).reshape(-1, self.n_rows)
        if form == "gaussian":
            from scipy.stats import norm

            var = np.add.reduceat(np.maximum(q, 0.0), self.starts, axis=0)
            return -float(norm.ppf(p)) * np.sqrt(var)
        if form != "thesis":
            raise InputError("form", form, "must be thesis or gaussian")
        # (4.26) corrected (notes 4.2 form (a)): sum over I(t) of sqrt(alpha q)
        return -np.add.reduceat(np.sqrt(np.maximum(alpha * q, 0.0)), self.starts, axis=0)


class ChanceTarget:
    """Mixin of the MPC settings (impulsive and continuous): the chance level ``alpha`` of
    ``p`` (chi2_6^-1(p), rounded as the thesis unless ``alpha_thesis_rounding`` is off) and the
    terminal state ``x_f`` (position ``rho_f_m``, zero velocity). The class using it defines
    ``p``, ``alpha_thesis_rounding`` and ``rho_f_m``."""

    p: float
    alpha_thesis_rounding: bool
    rho_f_m: tuple[float, float, float]

    @property
    def alpha(self) -> float:
        return chi2_level(self.p, 6, self.alpha_thesis_rounding)

    @property
    def x_f(self) -> np.ndarray:
        return np.concatenate([np.asarray(self.rho_f_m, float), np.zeros(3)])
