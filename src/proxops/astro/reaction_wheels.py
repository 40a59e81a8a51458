"""Three-axis reaction-wheel array and the attitude flatness maps (thesis Sec. 3.2.2).

Model (thesis (2.96)-(2.97), notes ch. 3 Sec. 1.2): the total angular momentum
``H_tot = J omega + H_rw`` is a constant BODY-frame vector (the thesis's model, kept in the
predictor and in the truth for reproduction, notes pitfall 14.5) and the wheel torque
``Hdot_rw`` is the input: ``J omega_dot + Hdot_rw + omega x H_tot = 0`` ([FIX]: the printed
(2.97) drops the dot on ``H_rw``).

The flat output is ``sigma = sigma_B/L`` (MRP of the body frame relative to the thesis LVLH
frame, passive DCM ``R(sigma) = R_L^B`` of (2.87)); ``omega = omega_B/I`` in body components;
``omega_LI = [0, -nu_dot, 0]`` in L components. Corrected formulas (notes ch. 3 Sec. 4.1):

    omega_BL = C(sigma)^-1 sigma_dot                                   (body)
    omega    = omega_BL + R(sigma) omega_LI                             (3.11)
    omega_dot = C^-1 (sigma_ddot - C_dot omega_BL) - omega_BL x (R omega_LI)
                + R omega_dot_LI                                        (3.12), R_dot = -[w_BL x] R
    Hdot_rw  = -J omega_dot - omega x H_tot                             (3.13) [FIX: -J, not -J^-1;
                                                                         R omega_dot_LI restored]
    H_rw     = H_tot - J omega                                          (3.14)

:func:`wheel_momentum` and :func:`wheel_torque` are written on component triples with plain
arithmetic, so the same source evaluates NumPy arrays (one row per instant, vectorized) and
CasADi expressions (the NLP and the QP linearization differentiate them exactly).
:func:`wheel_torque_point` is the compiled single-instant version used inside the truth's
right-hand side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from proxops.astro.mrp import dcm_from_mrp
from proxops.validation import InputError, require_finite

__all__ = [
    "ReactionWheelArray",
    "body_rate_from_mrp",
    "rotate_by_mrp",
    "saturate_wheel_torque",
    "wheel_momentum",
    "wheel_momentum_point",
    "wheel_momentum_rows",
    "wheel_torque",
    "wheel_torque_point",
    "wheel_torque_rows",
]


@dataclass(frozen=True)
class ReactionWheelArray:
    """Three orthogonal wheels along the body axes: per-axis momentum limit ``h_max`` [N m s]
    and torque limit ``hdot_max`` [N m] (thesis (3.6)-(3.7), symmetric bounds)."""

    h_max: np.ndarray
    hdot_max: np.ndarray

    def __post_init__(self) -> None:
        for name in ("h_max", "hdot_max"):
            v = np.broadcast_to(require_finite(name, getattr(self, name)), (3,)).astype(float)
            if np.any(v <= 0.0):
                raise InputError(name, v, "must be > 0 on every axis")
            object.__setattr__(self, name, v.copy())


# ---------------------------------------------------------------------------------------------
# generic component algebra (NumPy arrays or CasADi expressions)
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _lin(*terms):
    """Sum of ``coefficient * vector`` pairs, component by component."""
    return tuple(sum(c * v[i] for c, v in terms) for i in range(3))


def _matvec(M: np.ndarray, a):
    m = [[float(M[i, j]) for j in range(3)] for i in range(3)]  # plain floats (CasADi operands)
    return tuple(m[i][0] * a[0] + m[i][1] * a[1] + m[i][2] * a[2] for i in range(3))


def _dcm_apply(s, v):
    """``R(s) v`` with (2.87): ``v + (8 s x (s x v) - 4 (1 - s's) s x v) / (1 + s's)^2``."""
    s2 = _dot(s, s)
    sv = _cross(s, v)
    ssv = _cross(s, sv)
    d = (1.0 + s2) ** 2
    return _lin((1.0, v), (8.0 / d, ssv), (-4.0 * (1.0 - s2) / d, sv))


def _cinv_apply(s, v):
    """``C(s)^-1 v = 4/(1+s's)^2 [(1 - s's) v - 2 s x v + 2 s (s'v)]`` (notes, verified)."""
    s2 = _dot(s, s)
    f = 4.0 / (1.0 + s2) ** 2
    return _lin((f * (1.0 - s2), v), (-2.0 * f, _cross(s, v)), (2.0 * f * _dot(s, v), s))


def _cdot_apply(s, sd, v):
    """``C_dot v = [-2 (s'sd) v + 2 sd x v + 2 (sd (s'v) + s (sd'v))] / 4``."""
    return _lin((-0.5 * _dot(s, sd), v), (0.5, _cross(sd, v)), (0.5 * _dot(s, v), sd),
                (0.5 * _dot(sd, v), s))


def rotate_by_mrp(sigma, v):
    """``R(sigma) v`` (thesis (2.87), passive: A components to B components) on component
    triples; ``R(sigma)^T v = rotate_by_mrp(-sigma, v)``."""
    return _dcm_apply(sigma, v)


def body_rate_from_mrp(sigma, sigma_dot, omega_li):
    """``(omega_BL, omega)`` in body components from ``sigma``, ``sigma_dot`` and
    ``omega_LI`` (L components), thesis (3.11); component triples."""
    w_bl = _cinv_apply(sigma, sigma_dot)
    return w_bl, _lin((1.0, w_bl), (1.0, _dcm_apply(sigma, omega_li)))


def wheel_momentum(sigma, sigma_dot, omega_li, inertia: np.ndarray, h_tot):
    """Wheel momentum ``H_rw = H_tot - J omega`` (thesis (3.14)) [N m s], body components.

    ``sigma``, ``sigma_dot`` [1/s], ``omega_li`` [rad/s, L components] and ``h_tot`` [N m s,
    body] are component triples (three arrays of equal shape, or three CasADi expressions);
    ``inertia`` is the 3x3 matrix [kg m^2]. Returns a triple.
    """
    _, w = body_rate_from_mrp(sigma, sigma_dot, omega_li)
    Jw = _matvec(np.asarray(inertia, float), w)
    return tuple(h_tot[i] - Jw[i] for i in range(3))


def wheel_torque(sigma, sigma_dot, sigma_ddot, omega_li, omega_li_dot, inertia: np.ndarray,
                 h_tot):
    """Wheel torque ``Hdot_rw = -J omega_dot - omega x H_tot`` (thesis (3.12)-(3.13),
    corrected) [N m], body components; arguments as :func:`wheel_momentum` plus
    ``sigma_ddot`` [1/s^2] and ``omega_li_dot`` [rad/s^2, L components]."""
    w_bl, w = body_rate_from_mrp(sigma, sigma_dot, omega_li)
    r_wli = _dcm_apply(sigma, omega_li)
    acc = _cinv_apply(sigma, _lin((1.0, sigma_ddot), (-1.0, _cdot_apply(sigma, sigma_dot, w_bl))))
    # R_dot omega_LI = -omega_BL x (R omega_LI); plus R omega_dot_LI (dropped in the print)
    w_dot = _lin((1.0, acc), (-1.0, _cross(w_bl, r_wli)), (1.0, _dcm_apply(sigma, omega_li_dot)))
    Jwd = _matvec(np.asarray(inertia, float), w_dot)
    wxh = _cross(w, h_tot)
    return tuple(-Jwd[i] - wxh[i] for i in range(3))


def _triple(name: str, a: ArrayLike) -> tuple:
    x = np.atleast_2d(require_finite(name, a))
    if x.shape[-1] != 3:
        raise InputError(name, x.shape, "must have 3 columns")
    return x[:, 0], x[:, 1], x[:, 2]


def wheel_momentum_rows(sigma: ArrayLike, sigma_dot: ArrayLike, omega_li: ArrayLike,
                        inertia: ArrayLike, h_tot: ArrayLike) -> np.ndarray:
    """:func:`wheel_momentum` on (n, 3) arrays (one row per instant), returns (n, 3)."""
    out = wheel_momentum(_triple("sigma", sigma), _triple("sigma_dot", sigma_dot),
                         _triple("omega_li", omega_li), np.asarray(inertia, float),
                         np.asarray(h_tot, float))
    return np.stack(out, axis=1)


def wheel_torque_rows(sigma: ArrayLike, sigma_dot: ArrayLike, sigma_ddot: ArrayLike,
                      omega_li: ArrayLike, omega_li_dot: ArrayLike, inertia: ArrayLike,
                      h_tot: ArrayLike) -> np.ndarray:
    """:func:`wheel_torque` on (n, 3) arrays (one row per instant), returns (n, 3)."""
    out = wheel_torque(_triple("sigma", sigma), _triple("sigma_dot", sigma_dot),
                       _triple("sigma_ddot", sigma_ddot), _triple("omega_li", omega_li),
                       _triple("omega_li_dot", omega_li_dot), np.asarray(inertia, float),
                       np.asarray(h_tot, float))
    return np.stack(out, axis=1)



# ---------------------------------------------------------------------------------------------
# compiled single-instant versions (truth right-hand side)
@nb.njit(cache=True)
def _cinv_nb(s: np.ndarray) -> np.ndarray:
    s2 = s @ s
    S = np.zeros((3, 3))
    S[0, 1], S[0, 2], S[1, 0], S[1, 2], S[2, 0], S[2, 1] = -s[2], s[1], s[2], -s[0], -s[1], s[0]
    return 4.0 / (1.0 + s2) ** 2 * ((1.0 - s2) * np.eye(3) - 2.0 * S + 2.0 * np.outer(s, s))


@nb.njit(cache=True)
def wheel_momentum_point(sigma: np.ndarray, sigma_dot: np.ndarray, omega_li: np.ndarray,
                         inertia: np.ndarray, h_tot: np.ndarray) -> np.ndarray:
    """Compiled :func:`wheel_momentum` at one instant (arrays of shape (3,))."""
    w = _cinv_nb(sigma) @ sigma_dot + dcm_from_mrp(sigma) @ omega_li
    return h_tot - inertia @ w


@nb.njit(cache=True)
def wheel_torque_point(sigma: np.ndarray, sigma_dot: np.ndarray, sigma_ddot: np.ndarray,
                       omega_li: np.ndarray, omega_li_dot: np.ndarray, inertia: np.ndarray,
                       h_tot: np.ndarray) -> np.ndarray:
    """Compiled :func:`wheel_torque` at one instant (arrays of shape (3,))."""
    ci = _cinv_nb(sigma)
    R = dcm_from_mrp(sigma)
    w_bl = ci @ sigma_dot
    s, sd = sigma, sigma_dot
    cdot_w = 0.25 * (-2.0 * (s @ sd) * w_bl + 2.0 * np.cross(sd, w_bl)
                     + 2.0 * (sd * (s @ w_bl) + s * (sd @ w_bl)))
    w = w_bl + R @ omega_li
    w_dot = ci @ (sigma_ddot - cdot_w) - np.cross(w_bl, R @ omega_li) + R @ omega_li_dot
    return -inertia @ w_dot - np.cross(w, h_tot)


@nb.njit(cache=True)
def saturate_wheel_torque(h_rw: np.ndarray, hdot_cmd: np.ndarray, h_max: np.ndarray,
                          hdot_max: np.ndarray, h_drift: np.ndarray) -> np.ndarray:
    """Applied wheel torque ``u``: the command clipped to ``+-hdot_max``; on an axis whose
    momentum sits at ``+-h_max`` and whose rate ``u + h_drift`` would push it further, the
    torque that holds it, ``-h_drift`` (clipped), instead (notes ch. 3 Sec. 11.2). ``h_drift``
    is the momentum rate at zero torque (``omega x H_tot`` in the thesis model (2.97) with
    ``H_rw = H_tot - J omega``; zeros for a momentum that integrates the torque alone)."""
    out = np.empty(3)
    for i in range(3):
        u = min(max(hdot_cmd[i], -hdot_max[i]), hdot_max[i])
        rate = u + h_drift[i]
        if (h_rw[i] >= h_max[i] and rate > 0.0) or (h_rw[i] <= -h_max[i] and rate < 0.0):
            u = min(max(-h_drift[i], -hdot_max[i]), hdot_max[i])
        out[i] = u
    return out
