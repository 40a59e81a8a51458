"""Multiplicative EKF of a tumbling rigid body's attitude, rate and centre-of-mass offset.

The IBS chaser does not read the target's attitude from the truth: it measures it (for
example by lidar point-cloud pose estimation, of order 1 deg per axis) once per control
interval, and estimates the rate with a filter on the rigid-body rotation, with the beam's
known force and torque as inputs (issue 10).

Model (body axes B, principal, inertia ``I = diag(I_x, I_y, I_z)``; ``q`` the scalar-first
Hamilton quaternion ``q_I^B``, ``R = R(q)`` maps body to inertial coordinates)::

    dq/dt = 1/2 q * [0, omega]                                   (kinematics)
    I domega/dt = tau - omega x I omega + tau_w                  (Euler, tau_w white noise)
    tau = R^T M_I + (R^T F_I) x d                                (known force and torque)
    dd/dt = d_w                                                  (COM offset, random walk)

``F_I`` is the external force and ``M_I`` its torque about the body's *reference point*
(the geometric centre the force model knows), both inertial and held over a prediction;
``d`` is the unknown position of the centre of mass relative to that point (body axes), so
``(R^T F_I) x d`` is the torque the offset adds (``M_COM = M_C + F x d``, as in
:func:`proxops.sim.truth.ibs.com_torque`). The estimate is ``x_hat = (q_hat, omega_hat,
d_hat)``; the error state is ``e = (dtheta, domega, dd)`` with ``q = q_hat * [1, dtheta/2]``
(a rotation in body axes, the multiplicative EKF of Lefferts, Markley and Shuster 1982).
``F_I`` and ``M_I`` may be held in a frame turning at a constant rate (the IBS beam is fixed
in the chaser's LVLH frame, which turns 7 deg in a 120-s interval).
Its linear dynamics (``[a x]`` the cross-product matrix, ``v_B = R_hat^T v_I``)::

    ddtheta/dt = -[omega x] dtheta + domega
    I ddomega/dt = ([M_B x] - [d x][F_B x]) dtheta + ([(I omega) x] - [omega x] I) domega
                   + [F_B x] dd + tau_w

from ``R^T v_I = v_B + [v_B x] dtheta`` to first order. The measurement is an attitude,
``q_m = q * [1, v/2]`` with ``v ~ N(0, sigma^2 I_3)`` (body axes), whose residual
``2 vec(q_hat^-1 * q_m)`` is ``dtheta + v`` to first order (``H = [I_3 0 0]``).

The prediction integrates the nominal state with RK4 (sub-steps ``max_step_s``) and the
covariance with the transition ``Phi = I + A + A^2 / 2 + A^3 / 6``, ``A = (F_0 + F_1) h / 2``
(the Jacobians at both ends) of coarser steps ``h`` (``cov_step_s``) plus ``G Q_c G^T h``;
the sub-steps shorten with the rate (at most 0.1 rad of rotation per RK4 sub-step, 0.3 rad
per covariance step). The update is in Joseph form, then the error is folded into the
quaternion (the reset of the covariance, of order ``|dtheta|``, is left out as usual). The
compiled kernels (:func:`_predict`, :func:`_update`) carry the whole step;
:class:`RigidBodyAttitudeFilter` validates and holds the state.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from proxops.astro.mrp import skew
from proxops.astro.rotations import mat3t_vec, quat_mul
from proxops.numerics.finite import all_finite
from proxops.validation import InputError, require_finite, require_positive

__all__ = ["RigidBodyAttitudeFilter", "attitude_error", "attitude_error_angle", "quat_exp",
           "rotate_body"]

_N = 9  # error state: dtheta (3), domega (3), dd (3)


# ---------------------------------------------------------------------------- small kernels
@nb.njit(cache=True)
def _dcm(q: np.ndarray) -> np.ndarray:
    """``R`` (body -> inertial) of a unit quaternion ``q_I^B`` (no renormalization, unlike
    :func:`proxops.astro.rotations.dcm_from_quat`: the filter keeps ``q`` unit itself)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - w * z)
    R[0, 2] = 2.0 * (x * z + w * y)
    R[1, 0] = 2.0 * (x * y + w * z)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - w * x)
    R[2, 0] = 2.0 * (x * z - w * y)
    R[2, 1] = 2.0 * (y * z + w * x)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return R


@nb.njit(cache=True)
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@nb.njit(cache=True)
def _deriv(q, w, d, inertia, f_i, m_i):
    """(dq/dt, domega/dt) of the model (module docstring)."""
    R = _dcm(q)
    f_b = mat3t_vec(R, f_i)
    tau = mat3t_vec(R, m_i) + _cross(f_b, d)
    qd = np.empty(4)
    qd[0] = 0.5 * (-q[1] * w[0] - q[2] * w[1] - q[3] * w[2])
    qd[1] = 0.5 * (q[0] * w[0] + q[2] * w[2] - q[3] * w[1])
    qd[2] = 0.5 * (q[0] * w[1] - q[1] * w[2] + q[3] * w[0])
    qd[3] = 0.5 * (q[0] * w[2] + q[1] * w[1] - q[2] * w[0])
    iw = inertia * w
    wd = (tau - _cross(w, iw)) / inertia  # Euler's equations, diagonal inertia
    return qd, wd


@nb.njit(cache=True)
def _jacobian(q, w, d, inertia, f_i, m_i) -> np.ndarray:
    """``F`` of the error dynamics (module docstring) at the estimate."""
    R = _dcm(q)
    f_b = mat3t_vec(R, f_i)
    m_b = mat3t_vec(R, m_i)
    F = np.zeros((_N, _N))
    Sw = skew(w)
    inv = 1.0 / inertia
    F[0:3, 0:3] = -Sw
    for i in range(3):
        F[i, 3 + i] = 1.0
    Sf = skew(f_b)
    F[3:6, 0:3] = (skew(m_b) - skew(d) @ Sf) * inv.reshape(3, 1)
    J = skew(inertia * w) - Sw * inertia.reshape(1, 3)  # [(I w) x] - [w x] I
    F[3:6, 3:6] = J * inv.reshape(3, 1)
    F[3:6, 6:9] = Sf * inv.reshape(3, 1)
    return F


@nb.njit(cache=True)
def _turn(v: np.ndarray, axis: np.ndarray, rate: float, t: float) -> np.ndarray:
    """``v`` turned about the unit ``axis`` by ``rate t`` (Rodrigues' formula)."""
    if rate == 0.0:
        return v
    a = rate * t
    c, s = math.cos(a), math.sin(a)
    return v * c + _cross(axis, v) * s + axis * (axis[0] * v[0] + axis[1] * v[1]
                                                 + axis[2] * v[2]) * (1.0 - c)


@nb.njit(cache=True)
def _turn_into(out: np.ndarray, v: np.ndarray, axis: np.ndarray, rate: float, c: float,
               s: float) -> None:
    """``out = _turn(v, axis, rate, t)`` with ``c, s = cos, sin(rate t)`` given (Rodrigues'
    formula, the same operations in the same order, into a preallocated 3-vector)."""
    if rate == 0.0:
        out[0], out[1], out[2] = v[0], v[1], v[2]
        return
    dot = axis[0] * v[0] + axis[1] * v[1] + axis[2] * v[2]
    cr0 = axis[1] * v[2] - axis[2] * v[1]  # axis x v
    cr1 = axis[2] * v[0] - axis[0] * v[2]
    cr2 = axis[0] * v[1] - axis[1] * v[0]
    omc = 1.0 - c
    out[0] = v[0] * c + cr0 * s + axis[0] * dot * omc
    out[1] = v[1] * c + cr1 * s + axis[1] * dot * omc
    out[2] = v[2] * c + cr2 * s + axis[2] * dot * omc


@nb.njit(cache=True)
def _deriv_into(qd: np.ndarray, wd: np.ndarray, q: np.ndarray, w: np.ndarray, d: np.ndarray,
                inertia: np.ndarray, f_i: np.ndarray, m_i: np.ndarray) -> None:
    """:func:`_deriv` into preallocated ``qd`` (4) and ``wd`` (3): the kinematics and
    Euler's equations of the module docstring with ``tau = R^T M_I + (R^T F_I) x d``, the
    same operations in the same order as :func:`_dcm`, :func:`mat3t_vec` and
    :func:`_cross` (so the same bits), without their temporaries."""
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)  # R(q), as _dcm
    r01 = 2.0 * (qx * qy - qw * qz)
    r02 = 2.0 * (qx * qz + qw * qy)
    r10 = 2.0 * (qx * qy + qw * qz)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    r12 = 2.0 * (qy * qz - qw * qx)
    r20 = 2.0 * (qx * qz - qw * qy)
    r21 = 2.0 * (qy * qz + qw * qx)
    r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    fb0 = r00 * f_i[0] + r10 * f_i[1] + r20 * f_i[2]  # F_B = R^T F_I
    fb1 = r01 * f_i[0] + r11 * f_i[1] + r21 * f_i[2]
    fb2 = r02 * f_i[0] + r12 * f_i[1] + r22 * f_i[2]
    mb0 = r00 * m_i[0] + r10 * m_i[1] + r20 * m_i[2]  # M_B = R^T M_I
    mb1 = r01 * m_i[0] + r11 * m_i[1] + r21 * m_i[2]
    mb2 = r02 * m_i[0] + r12 * m_i[1] + r22 * m_i[2]
    t0 = mb0 + (fb1 * d[2] - fb2 * d[1])  # tau = M_B + F_B x d
    t1 = mb1 + (fb2 * d[0] - fb0 * d[2])
    t2 = mb2 + (fb0 * d[1] - fb1 * d[0])
    qd[0] = 0.5 * (-qx * w[0] - qy * w[1] - qz * w[2])  # dq/dt = 1/2 q * [0, omega]
    qd[1] = 0.5 * (qw * w[0] + qy * w[2] - qz * w[1])
    qd[2] = 0.5 * (qw * w[1] - qx * w[2] + qz * w[0])
    qd[3] = 0.5 * (qw * w[2] + qx * w[1] - qy * w[0])
    iw0, iw1, iw2 = inertia[0] * w[0], inertia[1] * w[1], inertia[2] * w[2]
    wd[0] = (t0 - (w[1] * iw2 - w[2] * iw1)) / inertia[0]  # I dw/dt = tau - w x I w
    wd[1] = (t1 - (w[2] * iw0 - w[0] * iw2)) / inertia[1]
    wd[2] = (t2 - (w[0] * iw1 - w[1] * iw0)) / inertia[2]


@nb.njit(cache=True)
def _inputs_into(f_out: np.ndarray, m_out: np.ndarray, f_i0: np.ndarray, m_i0: np.ndarray,
                 axis: np.ndarray, rate: float, t: float) -> None:
    """The force and torque at time ``t`` (turned with the frame by ``rate t`` about
    ``axis``, :func:`_turn_into`) into ``f_out`` / ``m_out``: one sine and cosine for both."""
    a = rate * t
    c, s = math.cos(a), math.sin(a)
    _turn_into(f_out, f_i0, axis, rate, c, s)
    _turn_into(m_out, m_i0, axis, rate, c, s)


@nb.njit(cache=True)
def _stage_into(qs: np.ndarray, ws: np.ndarray, q: np.ndarray, w: np.ndarray, hk: float,
                kq: np.ndarray, kw: np.ndarray) -> None:
    """An RK4 stage's state ``(q + hk kq, w + hk kw)`` into ``qs`` (4) / ``ws`` (3)."""
    for i in range(4):
        qs[i] = q[i] + hk * kq[i]
    for i in range(3):
        ws[i] = w[i] + hk * kw[i]


@nb.njit(cache=True)
def _predict(q, w, d, P, inertia, f_i0, m_i0, dt, max_step, q_torque, q_com, omega_f,
             cov_step):
    """Propagate the estimate and covariance over ``dt`` (module docstring): RK4 sub-steps
    of at most ``max_step`` on the state; the covariance every ``cov_step`` or fewer seconds
    (a whole number of sub-steps) with the third-order transition of the mean of the
    Jacobians at the step's two ends. The inputs turn with the frame of angular velocity
    ``omega_f``.

    The RK4 stages work in preallocated vectors (:func:`_deriv_into`, :func:`_turn_into`,
    one sine and cosine per instant for the force and the torque): the arithmetic of
    the first form (array expressions on :func:`_deriv` and :func:`_turn`, kept in
    ``tests/test_target_attitude_filter.py``) in the same order, bit for bit, at half its
    cost."""
    rate = math.sqrt(omega_f[0] ** 2 + omega_f[1] ** 2 + omega_f[2] ** 2)
    axis = omega_f / rate if rate > 0.0 else omega_f
    # sub-steps no longer than max_step, nor than 0.1 rad of rotation (RK4); covariance steps
    # no longer than cov_step, nor than 0.3 rad (the truncated transition's accuracy)
    w_n = math.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2)
    n_sub = max(1, int(math.ceil(dt / max_step - 1e-12)),  # noqa: RUF046 (numba)
                int(math.ceil(dt * w_n / 0.1 - 1e-12)))  # noqa: RUF046
    h = dt / n_sub
    per_cov = max(1, min(int(cov_step / h + 1e-9),
                         int(0.3 / (w_n * h)) if w_n > 0.0 else n_sub))
    eye = np.eye(_N)
    q, w = q.copy(), w.copy()
    f_s, m_s, f_m, m_m = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    f_e, m_e = np.empty(3), np.empty(3)
    k1q, k2q, k3q, k4q = np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    k1w, k2w, k3w, k4w = np.empty(3), np.empty(3), np.empty(3), np.empty(3)
    qs, ws = np.empty(4), np.empty(3)  # a stage's state
    h2 = 0.5 * h  # as "0.5 * h * k" evaluates: (0.5 h) k
    h6 = h / 6.0
    j = 0
    F0 = _jacobian(q, w, d, inertia, f_i0, m_i0)
    while j < n_sub:
        m = min(per_cov, n_sub - j)
        hc = m * h
        for _ in range(m):  # RK4 on (q, omega), eqs. of the module docstring
            t0 = j * h  # the inputs at the sub-step's start, middle and end
            _inputs_into(f_s, m_s, f_i0, m_i0, axis, rate, t0)
            _inputs_into(f_m, m_m, f_i0, m_i0, axis, rate, t0 + 0.5 * h)
            _inputs_into(f_e, m_e, f_i0, m_i0, axis, rate, t0 + h)
            _deriv_into(k1q, k1w, q, w, d, inertia, f_s, m_s)
            _stage_into(qs, ws, q, w, h2, k1q, k1w)
            _deriv_into(k2q, k2w, qs, ws, d, inertia, f_m, m_m)
            _stage_into(qs, ws, q, w, h2, k2q, k2w)
            _deriv_into(k3q, k3w, qs, ws, d, inertia, f_m, m_m)
            _stage_into(qs, ws, q, w, h, k3q, k3w)
            _deriv_into(k4q, k4w, qs, ws, d, inertia, f_e, m_e)
            for i in range(4):
                q[i] = q[i] + h6 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i])
            for i in range(3):
                w[i] = w[i] + h6 * (k1w[i] + 2.0 * k2w[i] + 2.0 * k3w[i] + k4w[i])
            nq = math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
            for i in range(4):
                q[i] = q[i] / nq
            j += 1
        # covariance: Phi = I + A + A^2 / 2 + A^3 / 6 with A = (F_0 + F_1) hc / 2, the mean
        # of the Jacobians at the step's ends (the body turns under the force meanwhile)
        _inputs_into(f_e, m_e, f_i0, m_i0, axis, rate, j * h)
        F1 = _jacobian(q, w, d, inertia, f_e, m_e)
        Fh = (0.5 * hc) * (F0 + F1)
        F2 = Fh @ Fh
        Phi = eye + Fh + 0.5 * F2 + (F2 @ Fh) / 6.0
        P = Phi @ P @ Phi.T
        for i in range(3):  # + G Q_c G^T hc
            P[3 + i, 3 + i] += q_torque / (inertia[i] * inertia[i]) * hc
            P[6 + i, 6 + i] += q_com * hc
        F0 = F1
    return q, w, 0.5 * (P + P.T)


@nb.njit(cache=True)
def _update(q, w, d, P, q_meas, sigma):
    """Attitude measurement update (Joseph form) and the fold of dtheta into q."""
    qi = np.array([q[0], -q[1], -q[2], -q[3]])
    dq = quat_mul(qi, q_meas)
    s = 2.0 if dq[0] >= 0.0 else -2.0  # the shorter of q_m and -q_m
    r = np.array([s * dq[1], s * dq[2], s * dq[3]])  # residual: dtheta + v
    S = P[0:3, 0:3] + sigma * sigma * np.eye(3)
    S_inv = np.linalg.inv(S)
    nis = r @ S_inv @ r  # normalised innovation squared (chi-square, 3 dof, if consistent)
    K = np.ascontiguousarray(P[:, 0:3]) @ S_inv
    x = K @ r
    IKH = np.eye(_N)
    IKH[:, 0:3] -= K
    P = IKH @ P @ IKH.T + (sigma * sigma) * (K @ K.T)
    corr = np.array([1.0, 0.5 * x[0], 0.5 * x[1], 0.5 * x[2]])
    q = quat_mul(q, corr)
    q = q / math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
    return q, w + x[3:6], d + x[6:9], 0.5 * (P + P.T), r, nis


@nb.njit(cache=True)
def _quat_exp(v: np.ndarray) -> np.ndarray:
    a = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    out = np.empty(4)
    out[0] = math.cos(0.5 * a)
    s = math.sin(0.5 * a) / a if a > 1e-300 else 0.5
    out[1], out[2], out[3] = s * v[0], s * v[1], s * v[2]
    return out


@nb.njit(cache=True)
def _rotate_body(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return quat_mul(q, _quat_exp(v))


@nb.njit(cache=True)
def attitude_error_angle(q_est: np.ndarray, q_true: np.ndarray) -> float:
    """``|dtheta|`` [rad] of :func:`attitude_error` (compiled, for per-step bookkeeping)."""
    c = abs(q_est[0] * q_true[0] + q_est[1] * q_true[1] + q_est[2] * q_true[2]
            + q_est[3] * q_true[3])  # scalar part of q_est^-1 q_true
    return 2.0 * math.acos(min(c, 1.0))


# ---------------------------------------------------------------------------- public helpers
def quat_exp(rotation_vector: ArrayLike) -> np.ndarray:
    """Unit quaternion ``[cos(a/2), sin(a/2) u]`` of the rotation vector ``a u`` [rad]."""
    return _quat_exp(np.ascontiguousarray(rotation_vector, dtype=float))


def rotate_body(q: ArrayLike, rotation_vector: ArrayLike) -> np.ndarray:
    """``q * exp(rotation_vector)``: ``q_I^B`` turned by a rotation given in body axes."""
    return _rotate_body(np.ascontiguousarray(q, dtype=float),
                        np.ascontiguousarray(rotation_vector, dtype=float))


def attitude_error(q_est: ArrayLike, q_true: ArrayLike) -> np.ndarray:
    """Rotation vector ``dtheta`` (body axes, rad) with ``q_true = q_est * exp(dtheta)``."""
    qe = np.asarray(q_est, float)
    dq = quat_mul(np.array([qe[0], -qe[1], -qe[2], -qe[3]]), np.asarray(q_true, float))
    if dq[0] < 0.0:
        dq = -dq
    s = float(np.linalg.norm(dq[1:]))
    if s < 1e-300:
        return np.zeros(3)
    return 2.0 * math.atan2(s, dq[0]) * dq[1:] / s


# ---------------------------------------------------------------------------- the filter
class RigidBodyAttitudeFilter:
    """Multiplicative EKF on a rigid body's attitude, rate and COM offset (module docstring).

    Parameters
    ----------
    inertia : array_like, shape (3,)
        Principal moments of inertia [kg m^2], all > 0.
    q0 : array_like, shape (4,)
        Initial attitude estimate ``q_I^B`` (scalar first; normalised here).
    omega0 : array_like, shape (3,)
        Initial rate estimate [rad/s], body axes.
    attitude_sigma : float
        Standard deviation of the measurement (and of ``q0``) per axis [rad], > 0.
    rate_sigma0 : float
        Standard deviation of ``omega0`` per axis [rad/s], > 0.
    com_sigma0 : float
        Standard deviation of the COM offset per axis [m], >= 0 (0: ``d`` is known to be 0
        and is not estimated: its gain is zero).
    torque_psd : float
        Power spectral density of the unmodelled torque ``tau_w`` per axis [N^2 m^2 s], >= 0.
    com_psd : float, optional
        PSD of the COM offset's random walk [m^2/s], >= 0 (default 0: a constant).
    max_step_s : float, optional
        Longest RK4 sub-step of a prediction [s], > 0 (default 10: at 2 deg/s the local
        error is ~4e-5 rad per sub-step).
    cov_step_s : float, optional
        Longest covariance step [s], > 0 (default 30; rounded down to whole RK4 sub-steps).
        With the Jacobian of the step's start only (not the mean of both ends), 30 s missed
        the body's turn under the force and the tests' Monte Carlo NEES rose to 13 against 9.
    """

    def __init__(self, inertia: ArrayLike, q0: ArrayLike, omega0: ArrayLike,
                 attitude_sigma: float, rate_sigma0: float, com_sigma0: float,
                 torque_psd: float, com_psd: float = 0.0, max_step_s: float = 10.0,
                 cov_step_s: float = 30.0) -> None:
        self.inertia = _vector("inertia", inertia, 3)
        if np.any(self.inertia <= 0.0):
            raise InputError("inertia", self.inertia.tolist(), "must be > 0 on every axis")
        q = _vector("q0", q0, 4)
        nq = float(np.linalg.norm(q))
        if not abs(nq - 1.0) < 1e-6:
            raise InputError("q0", q.tolist(), "must be a unit quaternion (|q| = 1)")
        self.q = q / nq
        self.omega = _vector("omega0", omega0, 3)
        self.d = np.zeros(3)
        self.sigma = float(require_positive("attitude_sigma", attitude_sigma))
        s_w = float(require_positive("rate_sigma0", rate_sigma0))
        s_d = _nonnegative("com_sigma0", com_sigma0)
        self.torque_psd = _nonnegative("torque_psd", torque_psd)
        self.com_psd = _nonnegative("com_psd", com_psd)
        if s_d == 0.0 and self.com_psd > 0.0:
            raise InputError("com_psd", self.com_psd,
                             "must be 0 when com_sigma0 = 0 (the offset is not estimated)")
        self.max_step_s = float(require_positive("max_step_s", max_step_s))
        self.cov_step_s = float(require_positive("cov_step_s", cov_step_s))
        self.P = np.diag([self.sigma**2] * 3 + [s_w**2] * 3 + [s_d**2] * 3)
        self.last_nis = 0.0

    @classmethod
    def from_two_measurements(cls, inertia: ArrayLike, q_m0: ArrayLike, q_m1: ArrayLike,
                              dt: float, attitude_sigma: float, rate_sigma0: float,
                              com_sigma0: float, torque_psd: float, com_psd: float = 0.0,
                              max_step_s: float = 10.0, cov_step_s: float = 30.0,
                              force_inertial: ArrayLike = (0.0, 0.0, 0.0),
                              torque_inertial: ArrayLike = (0.0, 0.0, 0.0),
                              frame_rate: ArrayLike = (0.0, 0.0, 0.0)
                              ) -> RigidBodyAttitudeFilter:
        """A filter at the instant of ``q_m1``, started from two attitude samples ``dt`` apart.

        The rate is found by shooting: ``omega_0`` such that the model (COM offset 0, the
        given force and torque) carries ``q_m0`` onto ``q_m1`` over ``dt`` (Newton on the
        rotation-vector residual, its Jacobian by finite differences); the state at ``q_m1``
        is the propagated one. A zero rate guess on a body turning at 0.2 deg/s would be
        24 deg off at the next 120-s sample, and the mean rate ``log(q_m0^-1 q_m1) / dt``
        misses the nutation over ``dt`` (up to a quarter of the transverse rate for the
        Zenit-2). Prior covariance: with the samples' noises ``n_0, n_1`` and the model's
        transition ``A`` over ``dt`` (finite differences), the shooting's error is
        ``domega_0 = A_tw^-1 (n_1 - A_tt n_0)``, so the error at ``q_m1`` is
        ``(n_1, A_wt n_0 + A_ww domega_0)``, a linear map ``M`` of ``(n_0, n_1)``:
        ``P = sigma^2 M M^T`` on (dtheta, domega), plus ``rate_sigma0^2`` on the rate
        (unmodelled torque) and ``com_sigma0^2`` on the offset.
        """
        dt = float(require_positive("dt", dt))
        q0 = _vector("q_m0", q_m0, 4)
        q1 = _vector("q_m1", q_m1, 4)
        q0, q1 = q0 / np.linalg.norm(q0), q1 / np.linalg.norm(q1)
        flt = cls(inertia, q1, attitude_error(q0, q1) / dt, attitude_sigma, rate_sigma0,
                  com_sigma0, torque_psd, com_psd, max_step_s, cov_step_s)
        f = np.ascontiguousarray(force_inertial, dtype=float)
        m = np.ascontiguousarray(torque_inertial, dtype=float)
        wf = np.ascontiguousarray(frame_rate, dtype=float)
        zero3, eye9 = np.zeros(3), np.eye(_N)

        def prop(q: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            qp, wp, _ = _predict(q, w, zero3, eye9, flt.inertia, f, m, dt, flt.max_step_s,
                                 0.0, 0.0, wf, flt.cov_step_s)
            return qp, wp

        w0 = flt.omega.copy()
        eps = 1e-7  # rad/s: finite-difference step (rates ~1e-3 rad/s)
        for _ in range(20):  # Newton on attitude_error(prop(q0, w0), q1) = 0
            qp, _ = prop(q0, w0)
            r = attitude_error(qp, q1)
            if np.linalg.norm(r) < 1e-13:
                break
            J = np.empty((3, 3))
            for k in range(3):
                dw = np.zeros(3)
                dw[k] = eps
                J[:, k] = (attitude_error(prop(q0, w0 + dw)[0], q1) - r) / eps
            w0 = w0 - np.linalg.solve(J, r)
        else:
            raise InputError("q_m1", q1.tolist(), "no rate carries q_m0 onto q_m1 over dt "
                             "(shooting did not converge)")
        qn, wn = prop(q0, w0)
        A = np.empty((6, 6))  # d(theta_1, omega_1) / d(theta_0, omega_0), finite differences
        for k in range(6):
            e = np.zeros(6)
            e[k] = 1e-7
            qk, wk = prop(rotate_body(q0, e[:3]), w0 + e[3:])
            A[:, k] = np.concatenate([attitude_error(qn, qk), wk - wn]) / 1e-7
        Ainv = np.linalg.inv(A[0:3, 3:6])
        M = np.zeros((6, 6))
        M[0:3, 3:6] = np.eye(3)
        M[3:6, 0:3] = A[3:6, 0:3] - A[3:6, 3:6] @ Ainv @ A[0:3, 0:3]
        M[3:6, 3:6] = A[3:6, 3:6] @ Ainv
        flt.q, flt.omega = qn, wn
        flt.P[0:6, 0:6] = flt.sigma**2 * (M @ M.T)
        for k in range(3, 6):
            flt.P[k, k] += float(rate_sigma0) ** 2
        return flt

    def predict(self, dt: float, force_inertial: ArrayLike = (0.0, 0.0, 0.0),
                torque_inertial: ArrayLike = (0.0, 0.0, 0.0),
                frame_rate: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Time update over ``dt`` [s] with the force [N] and its torque about the reference
        point [N m], given in inertial axes at the start and held constant in a frame that
        turns at ``frame_rate`` [rad/s, inertial axes] (0: held inertially; the IBS beam
        is held in the chaser's LVLH frame, ``frame_rate = n h_hat``)."""
        dt = float(require_finite("dt", dt))
        if dt < 0.0:
            raise InputError("dt", dt, "must be >= 0 s")
        if dt == 0.0:
            return
        f = np.ascontiguousarray(force_inertial, dtype=float)
        m = np.ascontiguousarray(torque_inertial, dtype=float)
        wf = np.ascontiguousarray(frame_rate, dtype=float)
        self.q, self.omega, self.P = _predict(
            self.q, self.omega, self.d, self.P, self.inertia, f, m, dt, self.max_step_s,
            self.torque_psd, self.com_psd, wf, self.cov_step_s)

    def update(self, q_measured: ArrayLike) -> np.ndarray:
        """Measurement update with an attitude ``q_I^B``; returns the residual [rad] and
        keeps its normalised square ``r^T S^-1 r`` in :attr:`last_nis` (chi-square with 3
        degrees of freedom for a consistent filter: a divergence test for the caller)."""
        qm = np.ascontiguousarray(q_measured, dtype=float)
        self.q, self.omega, self.d, self.P, r, self.last_nis = _update(
            self.q, self.omega, self.d, self.P, qm, self.sigma)
        return r

    def healthy(self, nis_gate: float = 50.0) -> bool:
        """Finite state and covariance, and the last innovation within ``nis_gate``."""
        return bool(all_finite(self.P) and all_finite(self.omega) and self.last_nis <= nis_gate)

    def covariance_finite(self) -> bool:
        """Every entry of the covariance finite (``np.all(np.isfinite(P))``, compiled)."""
        return bool(all_finite(self.P))

    def advance(self, dt: float, force_inertial: np.ndarray, torque_inertial: np.ndarray,
                frame_rate: np.ndarray) -> None:
        """:meth:`predict` without its input checks, for a caller whose ``dt > 0`` and
        contiguous float 3-vectors are known good (the mission's step: the same kernel)."""
        self.q, self.omega, self.P = _predict(
            self.q, self.omega, self.d, self.P, self.inertia, force_inertial, torque_inertial,
            dt, self.max_step_s, self.torque_psd, self.com_psd, frame_rate, self.cov_step_s)

    def state_dict(self) -> dict:
        """The filter's state (for checkpoints)."""
        return {"q": self.q.copy(), "omega": self.omega.copy(), "d": self.d.copy(),
                "P": self.P.copy(), "last_nis": self.last_nis}

    def load_state_dict(self, st: dict) -> None:
        """Restore a state written by :meth:`state_dict`."""
        self.q, self.omega = np.array(st["q"], float), np.array(st["omega"], float)
        self.d, self.P = np.array(st["d"], float), np.array(st["P"], float)


def _vector(name: str, v: ArrayLike, size: int) -> np.ndarray:
    a = np.atleast_1d(require_finite(name, v)).astype(float)
    if a.shape != (size,):
        raise InputError(name, a.tolist(), f"must be a vector of {size} numbers")
    return a


def _nonnegative(name: str, v: float) -> float:
    x = float(require_finite(name, v))
    if x < 0.0:
        raise InputError(name, x, "must be >= 0")
    return x
