"""Modified equinoctial elements (MEE) and their Gauss variational equations.

Thesis eqs. (2.7)-(2.12) (notes ch. 1-2 Sec. 2.2, ch. 6 Sec. 1.3), Walker's elements
``mee = [p, f, g, h, k, L]``::

    p = a (1 - e^2),  f = e cos(w + W),  g = e sin(w + W),
    h = tan(i/2) cos W,  k = tan(i/2) sin W,  L = W + w + nu

They are singular only at ``i = 180 deg``. Positions and velocities are in the inertial frame
of the central body (I), SI units; perturbing accelerations enter the GVE in the local orbital
frame O = RTN ``(a_r, a_t, a_n)``, whose passive DCM ``R_I^O`` (thesis (6.2)-(6.3)) is
:func:`rtn_dcm`.

Corrections to the printed text (notes P3, P4): the first row of the GVE matrix (2.8) has
``2p/w`` in the *tangential* column, and (2.12) uses ``alpha^2 = h^2 - k^2`` (never its square
root). All functions are compiled (``numba.njit(cache=True)``).
"""

from __future__ import annotations

import numba as nb
import numpy as np

__all__ = [
    "gve_drift",
    "gve_matrix",
    "mee_from_rv",
    "mee_rate",
    "mee_rate_terms",
    "orbital_frame_rate",
    "rtn_dcm",
    "rv_from_mee",
    "rv_from_mee_terms",
]


@nb.njit(cache=True)
def rv_from_mee(mee: np.ndarray, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """Inertial position [m] and velocity [m/s] of the MEE ``[p, f, g, h, k, L]`` (thesis
    (2.11)-(2.12) with ``alpha^2 = h^2 - k^2``)."""
    L = mee[5]
    x, y, z, vx, vy, vz = rv_from_mee_terms(mee[0], mee[1], mee[2], mee[3], mee[4],
                                            np.cos(L), np.sin(L), mu)
    rv = np.empty(3)
    rv[0], rv[1], rv[2] = x, y, z
    vv = np.empty(3)
    vv[0], vv[1], vv[2] = vx, vy, vz
    return rv, vv


@nb.njit(cache=True)
def rv_from_mee_terms(p: float, f: float, g: float, h: float, k: float, cL: float, sL: float,
                      mu: float) -> tuple[float, float, float, float, float, float]:
    """:func:`rv_from_mee` as six floats ``(x, y, z, vx, vy, vz)``, from ``p, f, g, h, k`` and
    ``cos L, sin L`` (no allocation; the caller may reuse the two cosines)."""
    w = 1.0 + f * cL + g * sL
    s2 = 1.0 + h * h + k * k
    a2 = h * h - k * k  # thesis (2.12) [FIX]: alpha^2, may be negative
    r = p / w
    x = r / s2 * ((1.0 + a2) * cL + 2.0 * h * k * sL)
    y = r / s2 * ((1.0 - a2) * sL + 2.0 * h * k * cL)
    z = r / s2 * 2.0 * (h * sL - k * cL)
    c = np.sqrt(mu / p) / s2
    vx = -c * ((g + sL) * (1.0 + a2) - 2.0 * h * k * (f + cL))
    vy = -c * (-(f + cL) * (1.0 - a2) + 2.0 * h * k * (g + sL))
    vz = c * 2.0 * (h * cL + k * sL + f * h + g * k)
    return x, y, z, vx, vy, vz


@nb.njit(cache=True)
def mee_from_rv(r: np.ndarray, v: np.ndarray, mu: float) -> np.ndarray:
    """MEE ``[p, f, g, h, k, L]`` of an inertial state (L in (-pi, pi]; the caller unwraps).

    Standard inversion (Walker 1985; Betts): ``p = |h|^2/mu``, ``h, k`` from the angular
    momentum direction, ``f, g`` from the eccentricity vector in the equinoctial frame."""
    hv = np.cross(r, v)
    hn = np.sqrt(hv[0] ** 2 + hv[1] ** 2 + hv[2] ** 2)
    rn = np.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    hu = hv / hn
    p = hn * hn / mu
    den = 1.0 + hu[2]
    hh = -hu[1] / den
    kk = hu[0] / den
    s2 = 1.0 + hh * hh + kk * kk
    # equinoctial frame unit vectors f_hat, g_hat (in I)
    fh = np.array([1.0 - kk * kk + hh * hh, 2.0 * kk * hh, -2.0 * kk]) / s2
    gh = np.array([2.0 * kk * hh, 1.0 + kk * kk - hh * hh, 2.0 * hh]) / s2
    ev = np.cross(v, hv) / mu - r / rn
    f = ev[0] * fh[0] + ev[1] * fh[1] + ev[2] * fh[2]
    g = ev[0] * gh[0] + ev[1] * gh[1] + ev[2] * gh[2]
    X = r[0] * fh[0] + r[1] * fh[1] + r[2] * fh[2]
    Y = r[0] * gh[0] + r[1] * gh[1] + r[2] * gh[2]
    out = np.empty(6)
    out[0], out[1], out[2], out[3], out[4] = p, f, g, hh, kk
    out[5] = np.arctan2(Y, X)
    return out


@nb.njit(cache=True)
def gve_matrix(mee: np.ndarray, mu: float) -> np.ndarray:
    """``A(mee)`` (6x3) of the MEE Gauss variational equations (thesis (2.8), Walker's form,
    notes P3 [FIX]: ``2p/w`` in the tangential column); it multiplies ``[a_r, a_t, a_n]``."""
    L = mee[5]
    c, a01, a10, a11, a12, a20, a21, a22, a32, a42, a52 = _gve_entries(
        mee[0], mee[1], mee[2], mee[3], mee[4], np.cos(L), np.sin(L), mu)
    A = np.zeros((6, 3))
    A[0, 1] = a01
    A[1, 0], A[1, 1], A[1, 2] = a10, a11, a12
    A[2, 0], A[2, 1], A[2, 2] = a20, a21, a22
    A[3, 2], A[4, 2], A[5, 2] = a32, a42, a52
    return c * A


@nb.njit(cache=True)
def _gve_entries(p, f, g, h, k, cL, sL, mu):
    """``sqrt(p/mu)`` and the ten nonzero entries of (2.8)'s matrix before that factor."""
    w = 1.0 + f * cL + g * sL
    s2 = 1.0 + h * h + k * k
    q = h * sL - k * cL
    return (np.sqrt(p / mu), 2.0 * p / w, sL, ((1.0 + w) * cL + f) / w, -g * q / w, -cL,
            ((1.0 + w) * sL + g) / w, f * q / w, s2 * cL / (2.0 * w), s2 * sL / (2.0 * w),
            q / w)


@nb.njit(cache=True)
def mee_rate_terms(p: float, f: float, g: float, h: float, k: float, cL: float, sL: float,
                   mu: float, a_r: float, a_t: float, a_n: float, out: np.ndarray) -> None:
    """:func:`mee_rate` from ``p, f, g, h, k, cos L, sin L`` and the RTN acceleration
    components, written into ``out`` (6,): ``c(mee) + A(mee) a`` of (2.8), no allocation."""
    c, a01, a10, a11, a12, a20, a21, a22, a32, a42, a52 = _gve_entries(p, f, g, h, k, cL, sL,
                                                                       mu)
    w = 1.0 + f * cL + g * sL
    out[0] = c * a01 * a_t
    out[1] = c * (a10 * a_r + a11 * a_t + a12 * a_n)
    out[2] = c * (a20 * a_r + a21 * a_t + a22 * a_n)
    out[3] = c * a32 * a_n
    out[4] = c * a42 * a_n
    out[5] = np.sqrt(mu * p) * (w / p) ** 2 + c * a52 * a_n


@nb.njit(cache=True)
def gve_drift(mee: np.ndarray, mu: float) -> np.ndarray:
    """Keplerian drift ``c(mee) = [0, 0, 0, 0, 0, sqrt(mu p) (w/p)^2]`` (thesis (2.8))."""
    p, f, g, L = mee[0], mee[1], mee[2], mee[5]
    w = 1.0 + f * np.cos(L) + g * np.sin(L)
    c = np.zeros(6)
    c[5] = np.sqrt(mu * p) * (w / p) ** 2
    return c


@nb.njit(cache=True)
def mee_rate(mee: np.ndarray, mu: float, a_rtn: np.ndarray) -> np.ndarray:
    """``d mee / dt = c(mee) + A(mee) a_rtn`` for a perturbing acceleration in RTN [m/s^2]."""
    return gve_drift(mee, mu) + gve_matrix(mee, mu) @ a_rtn


@nb.njit(cache=True)
def rtn_dcm(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Passive ``R_I^O`` of the local orbital frame (thesis (6.2)-(6.3)): rows are
    ``i_O = r/|r|``, ``j_O = k_O x i_O``, ``k_O = r x v / |r x v|`` (I components)."""
    i = r / np.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    hv = np.cross(r, v)
    kz = hv / np.sqrt(hv[0] ** 2 + hv[1] ** 2 + hv[2] ** 2)
    j = np.cross(kz, i)
    R = np.empty((3, 3))
    R[0, :] = i
    R[1, :] = j
    R[2, :] = kz
    return R


@nb.njit(cache=True)
def orbital_frame_rate(r: np.ndarray, v: np.ndarray, a_n: float) -> np.ndarray:
    """``omega_O/I`` in O components, ``[|r| a_n / |h|, 0, |h| / |r|^2]`` (notes P27), for the
    normal component ``a_n`` [m/s^2] of the non-Keplerian acceleration."""
    hv = np.cross(r, v)
    hn = np.sqrt(hv[0] ** 2 + hv[1] ** 2 + hv[2] ** 2)
    rn = np.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    return np.array([rn * a_n / hn, 0.0, hn / (rn * rn)])
