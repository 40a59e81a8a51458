"""Nonlinear truth of the 6-DOF rendezvous (thesis Sec. 3.5.1, notes ch. 3 Sec. 11).

Translation: chaser and target under two-body gravity, both integrated in ECI (the notes'
"equivalent and simpler" form of the nonlinear relative dynamics (2.24)), the relative state
read in the target's thesis LVLH frame with (2.30). Impulses are velocity jumps of the chaser
along ``R(sigma)^T dR w_p (1 + eps_p) dV_p`` in LVLH (mishaps, notes 11.1; ``sigma`` is the
TRUE attitude at the impulse).

Attitude: the thesis model, the same as the predictor's (notes 11.2): ``sigma = sigma_B/L``
with kinematics (2.90) ``sigma_dot = C(sigma)(omega - R(sigma) omega_LI)``, the rigid body with
the wheels ``J omega_dot = -(Hdot_rw + omega x H_tot)`` with the constant body-frame
``H_tot`` (2.96)-(2.97), and the wheel momentum ``H_rw = H_tot - J omega`` (3.14), the quantity
the planner limits, integrated as ``d H_rw/dt = u + omega x H_tot``. (The integral of the
applied torque ``u`` alone differs from (3.14) by ``-int omega x H_tot dt``, the thesis model's
inconsistency of notes pitfall 14.5: measured up to 315 N m s on the cargo run, so saturating
on it made the truth clip wheels the plan kept inside their limits.)
The commanded torque is the flatness torque (3.13) of the planned attitude on the current
interval (one quintic polynomial piece of the spline between two nodes, passed as its Taylor
coefficients), evaluated with the target's TRUE ``nu_dot = |r x v| / r^2`` and ``nu_ddot =
-2 nu_dot (r . v) / r^2``; it is saturated per axis to ``+-Hdot_max``, and on an axis whose
momentum sits at ``+-H_max`` and would grow it is set to hold that momentum ([AMBIG] of notes
11.2, implemented as the notes recommend).

State (21): ``[r_target, v_target, r_chaser, v_chaser]`` (ECI, SI), ``sigma_B/L``,
``omega_B/I`` (body, rad/s), ``H_rw`` (body, N m s).
"""

from __future__ import annotations

from types import MappingProxyType

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from proxops.astro.elements import Elements, rv_from_coe
from proxops.astro.frames import R_LVLH_TO_THESIS, lvlh_dcm
from proxops.astro.mrp import dcm_from_mrp, mrp_kinematics_matrix
from proxops.astro.reaction_wheels import saturate_wheel_torque, wheel_torque_point
from proxops.astro.relative.inertial import relative_state_thesis, thesis_state_to_eci
from proxops.astro.thrusters import misalignment_dcm
from proxops.numerics.integrators import specialize
from proxops.sim.truth.base import TruthPlant
from proxops.validation import InputError, require_positive, require_shape

__all__ = ["RendezvousTruth", "rendezvous_rhs"]

# parameter vector: mu, J (9), J^-1 (9), H_tot (3), H_max (3), Hdot_max (3)
_NP = 28


@nb.njit(cache=True)
def _attitude_terms(t, y, params, command):
    mu = params[0]
    J = params[1:10].copy().reshape(3, 3)
    h_tot = params[19:22]
    rt = y[0:3]
    vt = y[3:6]
    r2 = rt @ rt
    hv = np.cross(rt, vt)
    nu_dot = np.sqrt(hv @ hv) / r2
    nu_ddot = -2.0 * nu_dot * (rt @ vt) / r2
    w_li = np.array([0.0, -nu_dot, 0.0])
    wd_li = np.array([0.0, -nu_ddot, 0.0])
    # commanded attitude on this interval: Taylor coefficients a_m (6 x 3) about command[0]
    tau = t - command[0]
    s = np.zeros(3)
    sd = np.zeros(3)
    sdd = np.zeros(3)
    for m in range(6):
        a = command[1 + 3 * m:4 + 3 * m]
        s += a * tau**m
        if m >= 1:
            sd += m * a * tau ** (m - 1)
        if m >= 2:
            sdd += m * (m - 1) * a * tau ** (m - 2)
    cmd = wheel_torque_point(s, sd, sdd, w_li, wd_li, J, h_tot)
    # the wheel momentum is the thesis's (3.14) H_rw = H_tot - J omega (the quantity the
    # planner limits); with (2.97) its rate is u + omega x H_tot, not u (notes pitfall 14.5)
    g = np.cross(y[15:18], h_tot)
    u = saturate_wheel_torque(y[18:21], cmd, params[22:25], params[25:28], g)
    return mu, w_li, u


@nb.njit(cache=True)
def rendezvous_rhs(t: float, y: np.ndarray, args) -> np.ndarray:
    """Right-hand side of the rendezvous truth (module docstring)."""
    params, command = args
    mu, w_li, u = _attitude_terms(t, y, params, command)
    Jinv = params[10:19].copy().reshape(3, 3)
    h_tot = params[19:22]
    dy = np.empty(21)
    for k in range(2):
        o = 6 * k
        r = y[o:o + 3]
        rn = np.sqrt(r @ r)
        dy[o:o + 3] = y[o + 3:o + 6]
        dy[o + 3:o + 6] = -mu / (rn * rn * rn) * r
    sigma = y[12:15]
    omega = y[15:18]
    dy[12:15] = mrp_kinematics_matrix(sigma) @ (omega - dcm_from_mrp(sigma) @ w_li)
    g = np.cross(omega, h_tot)
    dy[15:18] = -Jinv @ (u + g)
    # d/dt (H_tot - J omega) = u + omega x H_tot (2.97): the state stays equal to (3.14)
    dy[18:21] = u + g
    return dy


# own cached DOP853 copy (proxops.numerics.integrators); after editing rendezvous_rhs, clear
# the integrators' __pycache__ entries named dop853_rendezvous_truth*
_propagate = specialize(rendezvous_rhs, "dop853_rendezvous_truth")


class RendezvousTruth(TruthPlant):
    """Compiled chaser/target/attitude propagator (module docstring).

    ``inertia`` [kg m^2], ``h_tot`` [N m s, body], wheel limits ``h_max`` [N m s] and
    ``hdot_max`` [N m] per axis, ``mu`` [m^3/s^2]; ``rtol`` of DOP853 (absolute tolerances
    1e-6 m, 1e-9 m/s, 1e-12 on the attitude and wheels).
    """

    name = "rendezvous truth"
    state_layout = MappingProxyType({
        "r_target": slice(0, 3), "v_target": slice(3, 6), "r_chaser": slice(6, 9),
        "v_chaser": slice(9, 12), "sigma_b_l": slice(12, 15), "omega_b_i": slice(15, 18),
        "h_rw": slice(18, 21)})
    _propagator = staticmethod(_propagate)

    def __init__(self, inertia: ArrayLike, h_tot: ArrayLike, h_max: ArrayLike,
                 hdot_max: ArrayLike, mu: float, rtol: float = 1e-10) -> None:
        J = require_shape("inertia", inertia, (3, 3))
        self.mu = require_positive("mu", mu)
        self.inertia = J
        self.h_tot = require_shape("h_tot", h_tot, (3,))
        self.h_max = np.broadcast_to(np.asarray(h_max, float), (3,)).copy()
        self.hdot_max = np.broadcast_to(np.asarray(hdot_max, float), (3,)).copy()
        p = np.empty(_NP)
        p[0] = self.mu
        p[1:10] = J.ravel()
        p[10:19] = np.linalg.inv(J).ravel()
        p[19:22], p[22:25], p[25:28] = self.h_tot, self.h_max, self.hdot_max
        self.params = p
        super().__init__(rtol=require_positive("rtol", rtol),
                         atol=np.array([1e-6] * 3 + [1e-9] * 3 + [1e-6] * 3 + [1e-9] * 3
                                       + [1e-12] * 9))

    # --- inputs ----------------------------------------------------------------------------
    @staticmethod
    def command(t_start: float, taylor: ArrayLike) -> np.ndarray:
        """Command vector of an interval: start time [s] and the Taylor coefficients (6, 3) of
        the planned MRP about it (``sigma(t) = sum_m a_m (t - t_start)^m``)."""
        a = require_shape("taylor", taylor, (6, 3))
        return np.concatenate([[float(t_start)], a.ravel()])

    def args(self, inputs: np.ndarray) -> tuple:
        """Argument tuple: parameters and the interval's command (:meth:`command`)."""
        return (self.params, np.ascontiguousarray(inputs, dtype=np.float64))

    # --- state construction ------------------------------------------------------------------
    def initial_state(self, target: Elements, state_lvlh: ArrayLike, sigma: ArrayLike,
                      omega_b_l: ArrayLike = (0.0, 0.0, 0.0)) -> np.ndarray:
        """Truth state: the target's elements, the chaser's thesis-LVLH state, its attitude
        ``sigma_B/L`` and body rate relative to LVLH; the wheels hold
        ``H_tot - J omega_B/I``."""
        r_t, v_t = rv_from_coe(target, self.mu)
        y = np.empty(21)
        y[0:3], y[3:6] = r_t, v_t
        y[6:9], y[9:12] = thesis_state_to_eci(require_shape("state_lvlh", state_lvlh, (6,)),
                                              r_t, v_t)
        s = require_shape("sigma", sigma, (3,))
        nu_dot = np.linalg.norm(np.cross(r_t, v_t)) / (r_t @ r_t)
        w = np.asarray(omega_b_l, float) + dcm_from_mrp(s) @ np.array([0.0, -nu_dot, 0.0])
        y[12:15], y[15:18] = s, w
        y[18:21] = self.h_tot - self.inertia @ w
        return y

    def propagate(self, t0: float, y0: ArrayLike, t1: float, command: np.ndarray,
                  max_step: float = np.inf) -> np.ndarray:
        """Truth state at ``t1`` under the interval's attitude command."""
        y0 = require_shape("y", y0, (21,))
        if not t1 >= t0:
            raise InputError("t1", t1, f"must be >= t0 = {t0}")
        return self.integrate(t0, y0, t1, self.args(command), max_step)

    def apply_impulses(self, y: ArrayLike, directions_body: ArrayLike, dv: ArrayLike,
                       misalignment_rad: ArrayLike = (0.0, 0.0, 0.0),
                       level_error: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Copy of ``y`` after the thrusters fire ``dv`` (n_T,) [m/s] along their body
        ``directions_body`` (n_T, 3), with the array misalignment ``dR = exp([dtheta x])`` and
        the multiplicative level errors ``eps_p`` (notes 11.1). Returns the new state and the
        applied LVLH impulse [m/s]."""
        yy = require_shape("y", y, (21,)).copy()
        W = np.atleast_2d(np.asarray(directions_body, float))
        u = np.asarray(dv, float) * (1.0 if level_error is None
                                     else 1.0 + np.asarray(level_error, float))
        dR = misalignment_dcm(misalignment_rad)
        dv_lvlh = dcm_from_mrp(yy[12:15]).T @ (dR @ (W.T @ u))
        R = lvlh_dcm(yy[0:3], yy[3:6])
        yy[9:12] += R.T @ (R_LVLH_TO_THESIS.T @ dv_lvlh)
        return yy, dv_lvlh

    # --- outputs -------------------------------------------------------------------------------
    def relative_state(self, y: ArrayLike) -> np.ndarray:
        """Chaser state in the target's thesis LVLH frame, ``[rho, rho_dot]`` (6,)."""
        yy = require_shape("y", y, (21,))
        return relative_state_thesis(yy[0:3], yy[3:6], yy[6:9], yy[9:12])

    def attitude(self, t: float, y: ArrayLike, command: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(sigma, sigma_dot, sigma_ddot)`` of the truth at ``t`` under ``command`` (the
        measured attitude fed back to the QP, notes 11.2): ``sigma_dot`` from (2.90),
        ``sigma_ddot`` from its derivative with the applied wheel torque."""
        yy = require_shape("y", y, (21,))
        _, w_li, u = _attitude_terms(float(t), yy, self.params, command)
        rt, vt = yy[0:3], yy[3:6]
        r2 = rt @ rt
        nu_dot = np.linalg.norm(np.cross(rt, vt)) / r2
        wd_li = np.array([0.0, 2.0 * nu_dot * (rt @ vt) / r2, 0.0])
        s, w = yy[12:15], yy[15:18]
        R = dcm_from_mrp(s)
        C = mrp_kinematics_matrix(s)
        w_bl = w - R @ w_li
        sd = C @ w_bl
        w_dot = -np.linalg.solve(self.inertia, u + np.cross(w, self.h_tot))
        wbl_dot = w_dot + np.cross(w_bl, R @ w_li) - R @ wd_li
        cdot = 0.25 * (-2.0 * (s @ sd) * np.eye(3) + 2.0 * _skew(sd)
                       + 2.0 * (np.outer(sd, s) + np.outer(s, sd)))
        return s.copy(), sd, cdot @ w_bl + C @ wbl_dot


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
