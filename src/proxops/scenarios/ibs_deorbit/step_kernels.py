"""Compiled pieces of one IBS control step (:meth:`IbsMission.step`, issue 10 performance).

The closed loop spends most of a step outside the truth and the QP, in numpy calls on
6-vectors (each ~1 us of dispatch). These kernels do the same arithmetic in one compiled call
each, in the same order: ``A @ x`` and ``np.linalg.solve`` call the same BLAS / LAPACK
routines as numpy, so the mission's trajectory is unchanged to the last bit (checked by
``tests/test_ibs_step_kernels.py`` against the previous numpy code, step by step).

* :func:`sense` -- the virtual state and its measurement (paper Sec. 4.2, bounded uniform
  sensor noise of Sec. 2.4), and the membership of the true state in X;
* :func:`navigate` -- the Kalman measurement update ``x_hat = x_prior + L (y - x_prior)``
  (C = I) and the running maxima of the estimation error; :func:`navigation_prior` -- its
  time update with the applied commands and the feed-forwards' disturbances;
* :func:`attitude_step_inputs` (``target_attitude_source = "estimated"``) -- the chaser's
  beam model at its estimates: force and torque about the target's centre in inertial axes,
  and the LVLH frame's rate; :func:`estimated_momentum_clvlh` -- the target's momentum from
  an attitude / rate estimate (no bit-for-bit requirement: the option is new);
* :func:`beam_force_norm` -- ``|F|`` of the truth's nominal beam force, for the record (as
  :meth:`IbsTruth.beam_force_torque`, without the torque it discards);
* :func:`target_squared_norms` -- ``|r_T|^2``, ``|v_T|^2`` and ``|omega_T|^2`` of the truth
  state after an interval (the mean altitude, the recorded altitude and rate);
* :func:`mismatch` -- the one-step mismatch ``w = x+ - (A x + B u)`` against W (the
  controller's and the truth's) and the integral updates of the drag and (an option) radial
  feed-forwards.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from proxops.astro.frames import lvlh_dcm_nb
from proxops.astro.rotations import dcm_from_quat
from proxops.ibs.kernels import force_torque_exact_hull
from proxops.sim.truth.ibs import beam_geometry, relative_state_clvlh

__all__ = ["attitude_step_inputs", "beam_force_norm", "estimated_momentum_clvlh", "mismatch",
           "navigate", "navigation_prior", "sense", "target_squared_norms"]


@nb.njit(cache=True)
def _lvlh_rate(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``r x v / |r|^2``: the LVLH frame's Keplerian angular velocity (inertial axes)."""
    w = np.empty(3)
    w[0] = r[1] * v[2] - r[2] * v[1]
    w[1] = r[2] * v[0] - r[0] * v[2]
    w[2] = r[0] * v[1] - r[1] * v[0]
    return w / (r[0] ** 2 + r[1] ** 2 + r[2] ** 2)


@nb.njit(cache=True)
def attitude_step_inputs(y: np.ndarray, q_att: np.ndarray, x_ctrl: np.ndarray,
                         r_ref: np.ndarray, d_v: float, r_c: float, h_c: float,
                         dirs: np.ndarray, weights: np.ndarray, hull: np.ndarray,
                         f_full: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F_I, M_I, omega_LVLH): the beam's force on the target and its torque about the
    target's centre (paper eqs. 27-28 through the torque shortcut), inertial axes, at the
    estimated relative position ``rho = r_ref - x`` (Sec. 4.2) and attitude ``q_att``, and
    the chaser's LVLH rate (inertial axes), which the force and torque are held in."""
    R_ic = lvlh_dcm_nb(y[0:3], y[3:6])  # ECI -> CLVLH (the chaser's own orbit)
    R_ib = dcm_from_quat(q_att)  # body -> ECI
    rho = r_ref - x_ctrl[:3]
    R_cb = R_ib.T @ R_ic.T  # CLVLH -> body
    f_c, m_b = force_torque_exact_hull(rho, R_cb, d_v, r_c, h_c, dirs, weights, hull, f_full)
    return R_ic.T @ f_c, R_ib @ m_b, _lvlh_rate(y[0:3], y[3:6])


@nb.njit(cache=True)
def beam_force_norm(y: np.ndarray, d_v: float, r_c: float, h_c: float, dirs: np.ndarray,
                    weights: np.ndarray, hull: np.ndarray, f_full: np.ndarray) -> float:
    """``|F|`` of the nominal beam force on the target at state ``y`` [N] (paper eqs. 27-28
    at the true geometry, before the beam-noise scale): the force of
    :meth:`~proxops.sim.truth.IbsTruth.beam_force_torque`, its norm ``sqrt(F . F)``."""
    _, r_ocyl, R_cb = beam_geometry(y)
    f_b, _m = force_torque_exact_hull(r_ocyl, R_cb, d_v, r_c, h_c, dirs, weights, hull, f_full)
    return math.sqrt(np.dot(f_b, f_b))


@nb.njit(cache=True)
def estimated_momentum_clvlh(y: np.ndarray, q: np.ndarray, w: np.ndarray,
                             inertia: np.ndarray, relative: bool) -> np.ndarray:
    """``I omega`` (or ``I (omega - omega_LVLH)``) of an estimate ``(q_I^B, omega)`` in CLVLH
    (as :meth:`IbsMission.target_momentum_clvlh` for the truth)."""
    R_ic = lvlh_dcm_nb(y[0:3], y[3:6])
    R_cb = dcm_from_quat(q).T @ R_ic.T  # CLVLH -> body
    ww = w.copy()
    if relative:
        n_z = np.sqrt(np.sum(_lvlh_rate(y[0:3], y[3:6]) ** 2))
        ww = ww - n_z * R_cb[:, 2]  # omega_LVLH in body axes: R_cb (0, 0, n_z)
    return R_cb.T @ (inertia * ww)


@nb.njit(cache=True)
def sense(y: np.ndarray, r_ref: np.ndarray, sensor_r: float, sensor_v: float,
          uniforms: np.ndarray, tu: float, x_rows: np.ndarray,
          x_rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """True and measured virtual state ``x = (r_ref - r_T^C, -v_T^C)`` [m, m/min] and whether
    the true one lies in X.

    ``uniforms``: 6 draws in [0, 1) from the mission's generator; the noise is
    ``low + (high - low) U`` with ``(low, high) = (-s, s)``, numpy's ``Generator.uniform``
    formula. ``x_rows``, ``x_rhs``: X's rows and right-hand sides (tolerance included).
    """
    rho, vel = relative_state_clvlh(y)
    x = np.empty(6)
    xm = np.empty(6)
    for i in range(3):
        x[i] = r_ref[i] - rho[i]
        x[3 + i] = -vel[i]
    for i in range(3):
        xm[i] = x[i] + (-sensor_r + (sensor_r - -sensor_r) * uniforms[i])
        xm[3 + i] = x[3 + i] + (-sensor_v + (sensor_v - -sensor_v) * uniforms[3 + i])
    for i in range(3, 6):  # m/s -> m/min
        x[i] *= tu
        xm[i] *= tu
    return x, xm, bool(np.all(x_rows @ x <= x_rhs))


@nb.njit(cache=True)
def navigate(x_meas: np.ndarray, x_true: np.ndarray, x_prior: np.ndarray, L: np.ndarray,
             e_sup: np.ndarray, err_max: np.ndarray, usage_max: np.ndarray) -> np.ndarray:
    """Kalman measurement update (C = I): ``x_hat = x_prior + L (x_meas - x_prior)``.

    Updates ``err_max`` (max ``|x_hat - x_true|``) and ``usage_max`` (max of that error over
    its guaranteed bound ``e_sup``) in place; returns ``x_hat``.
    """
    x_hat = x_prior + L @ (x_meas - x_prior)
    for i in range(6):
        e = abs(x_hat[i] - x_true[i])
        err_max[i] = max(err_max[i], e)
        usage_max[i] = max(usage_max[i], e / e_sup[i])
    return x_hat


@nb.njit(cache=True)
def navigation_prior(A: np.ndarray, x_hat: np.ndarray, B: np.ndarray, u_applied: np.ndarray,
                     tu2: float, d_y: float, d_x: float) -> np.ndarray:
    """Kalman time update ``x_prior = A x_hat + B u`` (HCW model, eqs. 32-38) with ``u`` the
    applied mean acceleration in m/min^2 (``u_applied * tu2``) plus the disturbances the
    feed-forwards cancel (``d_y`` along-track, ``d_x`` radial; 0 when not fed): the numpy
    expression of the step, the same BLAS calls (contiguous ``A``, ``B``)."""
    u = u_applied * tu2
    u[1] += d_y
    u[0] += d_x
    return A @ x_hat + B @ u


@nb.njit(cache=True)
def mismatch(x_ctrl: np.ndarray, x_true: np.ndarray, xc0: np.ndarray, xt0: np.ndarray,
             u0: np.ndarray, A: np.ndarray, B: np.ndarray, W: np.ndarray, W_proc: np.ndarray,
             w_usage_max: np.ndarray, w_truth_usage_max: np.ndarray, gain: float,
             d_hat: float, d_lim: float, gain_x: float = 0.0, d_x: float = 0.0,
             d_lim_x: float = 0.0) -> tuple[float, float]:
    """One-step mismatch of the last interval against W; returns the new along-track (drag)
    and radial disturbance estimates.

    ``w_hat = x_ctrl - (A xc0 + B u0)`` (what the controller sees) over W's half-widths and
    ``w = x_true - (A xt0 + B u0)`` (the truth's) over the process part of W update
    ``w_usage_max`` and ``w_truth_usage_max`` in place. The velocity part of ``w_hat`` is
    ``B_v d`` for a constant disturbance ``d`` held over the step; with ``gain > 0``
    (``drag_feedforward_gain``) ``d_hat <- clip(d_hat + gain (B_v^-1 w_hat_v)_y, -d_lim,
    d_lim)``, and with ``gain_x > 0`` (``radial_feedforward_gain``, an option) ``d_x <-
    clip(d_x + gain_x (B_v^-1 w_hat_v)_x, -d_lim_x, d_lim_x)``, from the one solve.
    """
    w_hat = x_ctrl - (A @ xc0 + B @ u0)  # A, B contiguous: BLAS, as numpy (a copy for a view)
    w_true = x_true - (A @ xt0 + B @ u0)
    for i in range(6):
        w_usage_max[i] = max(w_usage_max[i], abs(w_hat[i]) / W[i])
        w_truth_usage_max[i] = max(w_truth_usage_max[i], abs(w_true[i]) / W_proc[i])
    if gain > 0.0 or gain_x > 0.0:
        d_res = np.linalg.solve(B[3:6], w_hat[3:6])
        if gain > 0.0:
            d_hat = min(max(d_hat + gain * d_res[1], -d_lim), d_lim)
        if gain_x > 0.0:
            d_x = min(max(d_x + gain_x * d_res[0], -d_lim_x), d_lim_x)
    return d_hat, d_x


@nb.njit(cache=True)
def target_squared_norms(y: np.ndarray) -> tuple[float, float, float]:
    """``(r_T . r_T, v_T . v_T, omega_T . omega_T)`` of the truth state ``y``: each the
    ``np.dot`` of a contiguous 3-vector (numpy's ``v @ v``: the same BLAS sum), in one call
    instead of four numpy dispatches per step."""
    r, v, w = y[6:9], y[9:12], y[16:19]
    return np.dot(r, r), np.dot(v, v), np.dot(w, w)
