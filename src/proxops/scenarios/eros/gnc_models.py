"""Prediction models of the Eros guidance and MPC (thesis Sec. 6.3-6.4, notes ch. 6 Sec. 3).

The GNC's low-fidelity models, batched and compiled so that the generic
:class:`proxops.control.ltv_mpc.LtvMpc` linearizes them in one call per step:

* **orbit** (6.37)-(6.40) with x = MEE [p, f, g, h, k, L] (m, -, -, -, -, rad), u = thrust
  acceleration in the local orbital frame O = RTN [m/s^2]:
  ``x' = c̃(x) + Ã(x) (a_grav(x, t) + u)``, a_grav the inhomogeneous spherical harmonics of
  degrees 2..n_max of the *estimated* coefficients (learning) or none (Keplerian baseline,
  n_max < 2), evaluated in the rotating asteroid frame A (R_I^A of thesis (6.1)) and rotated
  to O. No Sun, no SRP (thesis Sec. 6.4.1, the GNC's model).
* **attitude** with x = [σ_B/O, ω^B_B/I] (notes P18: σ relative to the orbital frame O),
  u = control torque in B [N m]:
  ``σ' = C(σ)(ω - R(σ) ω^O_O/I(t))`` (2.90), ``J ω' = -ω x J ω + T_grav(σ, r̆(t)) + T_u``
  (2.91), T_grav of the five point masses of Table 6.1 (2.93) in the point mass + estimated
  degree-2 field (learning) or the point mass only (baseline, notes P31). The orbit enters
  along the reference (r̆(t), R_I^O(t), ω^O_O/I(t)) at the MPC nodes; :class:`AttitudeNodes`
  holds those per horizon and the dynamics look the node up by its time.

The spherical harmonics, MEE and MRP algebra are the shared :mod:`proxops.astro.gravity_sh`,
:mod:`proxops.astro.mee` and :mod:`proxops.astro.mrp`. Both models are real-valued, so the MPC
uses central differences (``jacobian="central"``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba as nb
import numpy as np

from proxops.astro.gravity_sh import sh_acceleration
from proxops.astro.mee import gve_drift, gve_matrix, rtn_dcm, rv_from_mee
from proxops.astro.mrp import dcm_from_mrp, mrp_kinematics_matrix

__all__ = [
    "TABLE_6_1_MASSES",
    "Asteroid",
    "AttitudeNodes",
    "attitude_rates",
    "body_dcm_inertial_to_fixed",
    "gravity_rtn",
    "gravity_torque",
    "orbit_input_matrix",
    "orbit_rates",
    "point_mass_inertia",
]

TABLE_6_1_MASSES = np.array([[8.0, 0.0, 0.0, 200.0], [-2.0, -2.0, 0.0, 200.0],
                       [-2.0, 2.0, 0.0, 200.0], [-2.0, 0.0, -1.0, 200.0],
                       [-2.0, 0.0, 1.0, 200.0]])
"""Thesis Table 6.1: the spacecraft's five point masses, rows [x_B, y_B, z_B (m), m (kg)]."""


def point_mass_inertia(masses: np.ndarray = TABLE_6_1_MASSES) -> np.ndarray:
    """Inertia matrix [kg m^2] of point masses about the origin (thesis (6.59) from Table 6.1)."""
    r, m = masses[:, :3], masses[:, 3]
    return np.einsum("k,kij->ij", m, np.einsum("ki,ki->k", r, r)[:, None, None] * np.eye(3)
                     - r[:, :, None] * r[:, None, :])


@dataclass(frozen=True)
class Asteroid:
    """What the GNC knows of the asteroid: mu [m^3/s^2], R_e [m], rotation rate [rad/s] and
    initial phase θ_A [rad] (thesis (6.1); notes [UNSPEC] θ_A = 0)."""

    mu: float
    radius: float
    omega: float
    theta0: float = 0.0


@nb.njit(cache=True)
def body_dcm_inertial_to_fixed(t: float, omega: float, theta0: float) -> np.ndarray:
    """Passive R_I^A of thesis eq. (6.1) at time t [s]."""
    a = omega * t + theta0
    c, s = np.cos(a), np.sin(a)
    R = np.zeros((3, 3))
    R[0, 0], R[0, 1], R[1, 0], R[1, 1], R[2, 2] = c, s, -s, c, 1.0
    return R


@nb.njit(cache=True)
def _sh_inertial(r_I, t, mu, radius, C, S, n_max, omega, theta0):
    # inhomogeneous SH acceleration (degrees 2..n_max) at r_I, I components (thesis (2.14))
    if n_max < 2:
        return np.zeros(3)
    R = body_dcm_inertial_to_fixed(t, omega, theta0)
    return R.T @ sh_acceleration(R @ r_I, mu, radius, C, S, 2, n_max)


@nb.njit(cache=True)
def gravity_rtn(t: float, mee: np.ndarray, mu: float, radius: float, C: np.ndarray,
                S: np.ndarray, n_max: int, omega: float, theta0: float) -> np.ndarray:
    """Inhomogeneous gravity [a_r, a_t, a_n] [m/s^2] in O at the MEE state ``mee``."""
    r, v = rv_from_mee(mee, mu)
    return rtn_dcm(r, v) @ _sh_inertial(r, t, mu, radius, C, S, n_max, omega, theta0)


@nb.njit(cache=True)
def orbit_rates(t: np.ndarray, x: np.ndarray, u: np.ndarray, mu: float, radius: float,
                C: np.ndarray, S: np.ndarray, n_max: int, omega: float, theta0: float
                ) -> np.ndarray:
    """Batched MEE Gauss variational equations with SH gravity (thesis (6.13) without noise):
    t (K,), x (K, 6), u (K, 3) in RTN -> dx/dt (K, 6)."""
    K = x.shape[0]
    out = np.empty((K, 6))
    for k in range(K):
        mee = x[k].copy()
        a = gravity_rtn(t[k], mee, mu, radius, C, S, n_max, omega, theta0) + u[k]
        out[k] = gve_drift(mee, mu) + gve_matrix(mee, mu) @ a
    return out


@nb.njit(cache=True)
def orbit_input_matrix(x: np.ndarray, mu: float) -> np.ndarray:
    """Batched GVE matrix Ã(x) (K, 6, 3): the orbit model's input matrix B = df/du."""
    K = x.shape[0]
    out = np.empty((K, 6, 3))
    for k in range(K):
        out[k] = gve_matrix(x[k].copy(), mu)
    return out


@nb.njit(cache=True)
def gravity_torque(R_IB: np.ndarray, r_I: np.ndarray, t: float, masses: np.ndarray,
                   mu: float, radius: float, C: np.ndarray, S: np.ndarray, n_max: int,
                   omega: float, theta0: float) -> np.ndarray:
    """Gravity torque [N m] in B of the point masses (thesis (2.93)), point mass + SH 2..n_max.

    T = Σ_j m_j Δr_j x a(r + Δr_j) in B. The point-mass part is summed as the difference from
    the acceleration at the centre of mass (Σ m_j Δr_j = 0 for Table 6.1, so the term adds
    nothing), which avoids the cancellation of the large terms. Unrolled 3x3 algebra (no
    BLAS calls, no temporaries) since the attitude MPC evaluates it ~600 times per step."""
    rn = np.sqrt(r_I[0] ** 2 + r_I[1] ** 2 + r_I[2] ** 2)
    k0 = mu / rn**3
    ang = omega * t + theta0
    c, s = np.cos(ang), np.sin(ang)
    rA = np.empty(3)
    T0 = 0.0
    T1 = 0.0
    T2 = 0.0
    for j in range(masses.shape[0]):
        b0, b1, b2 = masses[j, 0], masses[j, 1], masses[j, 2]
        # Δr in I: R_IB^T Δr_B
        d0 = R_IB[0, 0] * b0 + R_IB[1, 0] * b1 + R_IB[2, 0] * b2
        d1 = R_IB[0, 1] * b0 + R_IB[1, 1] * b1 + R_IB[2, 1] * b2
        d2 = R_IB[0, 2] * b0 + R_IB[1, 2] * b1 + R_IB[2, 2] * b2
        x0, x1, x2 = r_I[0] + d0, r_I[1] + d1, r_I[2] + d2
        kj = mu / np.sqrt(x0 * x0 + x1 * x1 + x2 * x2) ** 3
        a0 = -kj * x0 + k0 * r_I[0]
        a1 = -kj * x1 + k0 * r_I[1]
        a2 = -kj * x2 + k0 * r_I[2]
        if n_max >= 2:  # inhomogeneous part in A, rotated back to I (thesis (6.1))
            rA[0], rA[1], rA[2] = c * x0 + s * x1, -s * x0 + c * x1, x2
            g = sh_acceleration(rA, mu, radius, C, S, 2, n_max)
            a0 += c * g[0] - s * g[1]
            a1 += s * g[0] + c * g[1]
            a2 += g[2]
        # a in B, then m Δr_B x a_B
        e0 = R_IB[0, 0] * a0 + R_IB[0, 1] * a1 + R_IB[0, 2] * a2
        e1 = R_IB[1, 0] * a0 + R_IB[1, 1] * a1 + R_IB[1, 2] * a2
        e2 = R_IB[2, 0] * a0 + R_IB[2, 1] * a1 + R_IB[2, 2] * a2
        m = masses[j, 3]
        T0 += m * (b1 * e2 - b2 * e1)
        T1 += m * (b2 * e0 - b0 * e2)
        T2 += m * (b0 * e1 - b1 * e0)
    out = np.empty(3)
    out[0], out[1], out[2] = T0, T1, T2
    return out


@nb.njit(cache=True)
def attitude_rates(t: np.ndarray, x: np.ndarray, u: np.ndarray, node_t: np.ndarray,
                   node_r: np.ndarray, node_RIO: np.ndarray, node_wO: np.ndarray,
                   J: np.ndarray, masses: np.ndarray, mu: float, radius: float,
                   C: np.ndarray, S: np.ndarray, n_max: int, omega: float, theta0: float
                   ) -> np.ndarray:
    """Batched attitude dynamics relative to the orbital frame along the reference orbit:
    t (K,) (each equal to a node time), x (K, 6) = [σ_B/O, ω_B/I], u (K, 3) torque in B."""
    K = x.shape[0]
    out = np.empty((K, 6))
    Jd = np.array([J[0, 0], J[1, 1], J[2, 2]])
    for k in range(K):
        i = min(np.searchsorted(node_t, t[k]), node_t.size - 1)  # the node at t[k]
        if i > 0 and abs(node_t[i - 1] - t[k]) < abs(node_t[i] - t[k]):
            i -= 1
        sig = x[k, :3].copy()
        w = x[k, 3:].copy()
        R_OB = dcm_from_mrp(sig)
        out[k, :3] = mrp_kinematics_matrix(sig) @ (w - R_OB @ node_wO[i])  # (2.90)
        R_IB = R_OB @ node_RIO[i]
        T = gravity_torque(R_IB, node_r[i], t[k], masses, mu, radius, C, S, n_max, omega,
                           theta0)
        out[k, 3:] = (T + u[k] - np.cross(w, J @ w)) / Jd  # (2.91), J diagonal
    return out


@dataclass
class AttitudeNodes:
    """The reference orbit at the attitude MPC's nodes: times t (K,) [s], positions r̆ (K, 3)
    [m, I], R_I^O (K, 3, 3) and ω^O_O/I (K, 3) [rad/s, O]."""

    t: np.ndarray
    r: np.ndarray
    R_IO: np.ndarray
    w_O: np.ndarray
