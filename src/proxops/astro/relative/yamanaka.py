"""Keplerian linear relative motion in true anomaly (thesis Sec. 2.5-2.7), THESIS LVLH frame.

Frame (thesis eq. 2.30): x along-track, y opposite the leader's orbit normal, z radial towards
the Earth; ``omega_L/I = [0, -nu_dot, 0]``. The physical relative state is
``x = [x, y, z, vx, vy, vz]`` (m, m/s); paper-LVLH states convert with
:data:`proxops.astro.frames.R_LVLH_TO_THESIS`.

* Tschauner-Hempel scaling (thesis eq. 2.33): ``x_tilde = U(nu) x`` with
  ``rho_tilde = rho_nu rho`` and ``v_tilde = -e sin(nu) rho + (rho_nu / nu_dot) rho_dot``
  (derivative of ``rho_tilde`` w.r.t. nu). ``x_tilde' = A_tilde(nu) x_tilde + B u_tilde``
  (eqs. 2.34-2.35) with ``u_tilde = u / (k^4 rho_nu^3)``; an impulse ``dV`` jumps the scaled
  velocity by ``dV / (k^2 rho_nu)``.
* Yamanaka-Ankersen fundamental matrix ``Phi_nu(J)`` and STM
  ``Phi(nu, nu0) = Phi_nu(J(nu0, nu)) Phi_nu0(0)^-1`` (eq. 2.36).
* Relative-parameter vector ``d = [d0..d5]`` [m] (eqs. 2.39-2.42): ``x_tilde = W(nu) d``;
  ``d0 = 0`` iff the relative orbit is periodic. ``d' = A_D d + C B u_tilde`` with ``A_D`` zero
  except ``A_D[2, 0] = -3 e / rho^2`` and ``A_D[3, 0] = 3 / rho^2`` (the converted text lost
  eq. 2.45; restored in the notes and checked here), transition ``Phi_D`` (eqs. 2.47-2.48) and
  impulse matrix ``B_D(nu) = W^-1 U B`` with the prefactor ``1 / (k^2 (e^2 - 1) rho_nu)`` that
  the printed eq. (2.61) omits.

Every function takes the true anomaly ``nu`` [rad] of the leader (unwrapped where a drift term
is involved) and a :class:`~proxops.astro.relative.orbit.LeaderOrbit` (or just ``e`` when
``k^2`` is not needed).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from proxops.astro.relative.orbit import LeaderOrbit, mean_from_true
from proxops.validation import require_finite, require_shape

__all__ = [
    "a_d_matrix",
    "apply_impulse_d",
    "b_d_input_matrix",
    "b_d_matrix",
    "d_to_state",
    "drift_integral",
    "from_scaled",
    "phi_d",
    "positions_from_d",
    "propagate_d",
    "relative_acceleration_matrix",
    "scaling_matrix",
    "state_to_d",
    "th_matrix",
    "to_scaled",
    "w_inverse",
    "w_matrix",
    "ya_fundamental",
    "ya_propagate",
    "ya_stm",
    "ya_time_factors",
    "ya_time_stm",
]


def _nu(nu: float) -> float:
    return float(require_finite("nu", nu))


def drift_integral(e: float, nu0: float, nu: float) -> float:
    """``J(nu0, nu) = int dtau / (1 + e cos tau)^2`` from the unwrapped mean anomaly (eq. 2.37)."""
    return float((mean_from_true(nu, e) - mean_from_true(nu0, e)) / (1.0 - e * e) ** 1.5)


def th_matrix(nu: float, e: float) -> np.ndarray:
    """``A_tilde(nu)`` of the scaled Tschauner-Hempel equations (thesis eq. 2.35)."""
    nu = _nu(nu)
    A = np.zeros((6, 6))
    A[0, 3] = A[1, 4] = A[2, 5] = 1.0
    A[3, 5] = 2.0
    A[4, 1] = -1.0
    A[5, 2] = 3.0 / (1.0 + e * np.cos(nu))
    A[5, 3] = -2.0
    return A


def scaling_matrix(nu: float, orbit: LeaderOrbit) -> np.ndarray:
    """``U(nu)`` with ``x_tilde = U x`` (thesis eq. 2.33)."""
    nu = _nu(nu)
    e = orbit.e
    rho = 1.0 + e * np.cos(nu)
    U = np.zeros((6, 6))
    U[0:3, 0:3] = rho * np.eye(3)
    U[3:6, 0:3] = -e * np.sin(nu) * np.eye(3)
    U[3:6, 3:6] = rho / orbit.nu_dot(nu) * np.eye(3)
    return U


def to_scaled(state: ArrayLike, nu: float, orbit: LeaderOrbit) -> np.ndarray:
    """Scaled TH state ``x_tilde`` of a physical thesis-LVLH state (thesis eq. 2.33)."""
    x = require_shape("state", state, (6,))
    return scaling_matrix(nu, orbit) @ x


def from_scaled(x_tilde: ArrayLike, nu: float, orbit: LeaderOrbit) -> np.ndarray:
    """Physical thesis-LVLH state of a scaled state (inverse of :func:`to_scaled`)."""
    xt = require_shape("x_tilde", x_tilde, (6,))
    nu = _nu(nu)
    e = orbit.e
    rho = 1.0 + e * np.cos(nu)
    pos = xt[0:3] / rho
    vel = orbit.nu_dot(nu) / rho * (xt[3:6] + e * np.sin(nu) * pos)
    return np.concatenate([pos, vel])


def ya_fundamental(nu: float, e: float, J: float) -> np.ndarray:
    """Yamanaka-Ankersen fundamental matrix ``Phi_nu`` (thesis Sec. 2.6); ``J``: drift integral."""
    nu = _nu(nu)
    c, s = np.cos(nu), np.sin(nu)
    c2, s2 = np.cos(2 * nu), np.sin(2 * nu)
    rho = 1.0 + e * c
    return np.array([
        [1.0, 0.0, -c * (1 + rho), s * (1 + rho), 0.0, 3 * rho**2 * J],
        [0.0, c, 0.0, 0.0, s, 0.0],
        [0.0, 0.0, s * rho, c * rho, 0.0, 2 - 3 * e * s * rho * J],
        [0.0, 0.0, 2 * s * rho, 2 * c * rho - e, 0.0, 3 * (1 - 2 * e * s * rho * J)],
        [0.0, -s, 0.0, 0.0, c, 0.0],
        [0.0, 0.0, c + e * c2, -s - e * s2, 0.0, -3 * e * ((c + e * c2) * J + s / rho)],
    ])


def ya_stm(nu: float, nu0: float, orbit: LeaderOrbit) -> np.ndarray:
    """Scaled-state transition ``Phi(nu, nu0) = Phi_nu(J) Phi_nu0(0)^-1`` (thesis eq. 2.36).

    ``nu`` and ``nu0`` are unwrapped; ``J`` comes from the mean anomaly (multi-revolution exact).
    """
    J = float(orbit.drift_integral(_nu(nu0), _nu(nu)))
    return ya_fundamental(nu, orbit.e, J) @ np.linalg.inv(ya_fundamental(nu0, orbit.e, 0.0))


def ya_propagate(state0: ArrayLike, nu0: float, nu: float, orbit: LeaderOrbit) -> np.ndarray:
    """Physical thesis-LVLH state at ``nu`` of the free linear motion from ``state0`` at ``nu0``."""
    xt0 = to_scaled(state0, nu0, orbit)
    return from_scaled(ya_stm(nu, nu0, orbit) @ xt0, nu, orbit)


def w_matrix(nu: float, e: float) -> np.ndarray:
    """``W(nu)`` with ``x_tilde = W d`` (thesis eq. 2.41): ``Phi_nu(J=0)`` with its columns
    reordered as [6, 4, 3, 1, 2, 5] (1-based)."""
    return ya_fundamental(nu, e, 0.0)[:, [5, 3, 2, 0, 1, 4]]


def w_inverse(nu: float, e: float) -> np.ndarray:
    """``C(nu) = W(nu)^-1`` in closed form (thesis eq. 2.42; ``det W = e^2 - 1``)."""
    nu = _nu(nu)
    c, s = np.cos(nu), np.sin(nu)
    rho = 1.0 + e * c
    f = e * e - 1.0
    M = np.array([
        [0, 0, -(e * e + 3 * e * c + 2), rho**2, 0, -e * s * rho],
        [0, 0, 3 * (e + c), -2 * c - e * (1 + c * c), 0, s * rho],
        [0, 0, 3 * s * (1 + e * c + e * e) / rho, -s * (2 + e * c), 0, 2 * e - c * rho],
        [f, 0, -3 * e * s * (2 + e * c) / rho, e * s * (2 + e * c), 0, e * c * rho - 2],
        [0, f * c, 0, 0, -f * s, 0],
        [0, f * s, 0, 0, f * c, 0],
    ], dtype=float)
    return M / f


def a_d_matrix(nu: float, e: float) -> np.ndarray:
    """``A_D(nu)`` of ``d' = A_D d`` (thesis eq. 2.45, restored): only the d0 column of rows
    d2 and d3 is non-zero."""
    rho = 1.0 + e * np.cos(_nu(nu))
    A = np.zeros((6, 6))
    A[2, 0] = -3.0 * e / rho**2
    A[3, 0] = 3.0 / rho**2
    return A


def phi_d(nu: float, nu0: float, orbit: LeaderOrbit | float) -> np.ndarray:
    """``Phi_D(nu, nu0)`` (thesis eqs. 2.47-2.48): identity except ``[2, 0] = -3 e J`` and
    ``[3, 0] = 3 J`` with ``J = J(nu0, nu)`` (unwrapped anomalies). ``orbit`` may be ``e``."""
    e = orbit.e if isinstance(orbit, LeaderOrbit) else float(orbit)
    J = drift_integral(e, _nu(nu0), _nu(nu))
    P = np.eye(6)
    P[2, 0] = -3.0 * e * J
    P[3, 0] = 3.0 * J
    return P


def propagate_d(d: ArrayLike, nu0: float, nu: float, orbit: LeaderOrbit | float) -> np.ndarray:
    """Free evolution of ``d`` from ``nu0`` to ``nu`` (only d2, d3 drift, through d0)."""
    return phi_d(nu, nu0, orbit) @ require_shape("d", d, (6,))


def b_d_matrix(nu: float, orbit: LeaderOrbit) -> np.ndarray:
    """Impulse matrix ``B_D(nu)`` (6x3): ``d+ = d + B_D dV`` with ``dV`` [m/s] in thesis LVLH.

    Thesis eq. (2.61) with its lost prefactor restored (notes Sec. 1.4)::

        B_D = 1/(k^2 (e^2-1) rho) [[rho^2, 0, -e s rho],
                                   [-2c - e(1+c^2), 0, s rho],
                                   [-s(2+ec), 0, 2e - c rho],
                                   [e s (2+ec), 0, e c rho - 2],
                                   [0, -(e^2-1) s, 0],
                                   [0, (e^2-1) c, 0]]
    """
    nu = _nu(nu)
    rho = 1.0 + orbit.e * np.cos(nu)
    return w_inverse(nu, orbit.e)[:, 3:6] / (orbit.k2 * rho)


def b_d_input_matrix(nu: float, orbit: LeaderOrbit) -> np.ndarray:
    """Continuous input matrix in ``dd/dnu = A_D d + B_u u`` for an acceleration ``u`` [m/s^2]
    in thesis LVLH: ``B_u = C B / (k^4 rho^3) = B_D / nu_dot``."""
    return b_d_matrix(nu, orbit) / orbit.nu_dot(_nu(nu))


def state_to_d(state: ArrayLike, nu: float, orbit: LeaderOrbit) -> np.ndarray:
    """Relative parameters ``d = W^-1(nu) U(nu) x`` of a physical thesis-LVLH state."""
    return w_inverse(nu, orbit.e) @ to_scaled(state, nu, orbit)


def d_to_state(d: ArrayLike, nu: float, orbit: LeaderOrbit) -> np.ndarray:
    """Physical thesis-LVLH state of the parameters ``d`` at ``nu``."""
    dd = require_shape("d", d, (6,))
    return from_scaled(w_matrix(nu, orbit.e) @ dd, nu, orbit)


def apply_impulse_d(d: ArrayLike, dv: ArrayLike, nu: float, orbit: LeaderOrbit) -> np.ndarray:
    """``d+ = d + B_D(nu) dV`` (thesis eq. 2.60); ``dv`` [m/s] in thesis LVLH."""
    return require_shape("d", d, (6,)) + b_d_matrix(nu, orbit) @ require_shape("dv", dv, (3,))


def positions_from_d(d: ArrayLike, nus: ArrayLike, e: float) -> np.ndarray:
    """Positions [m] (n, 3) at the anomalies ``nus`` of the orbit whose parameters at each of
    those anomalies are ``d`` (exact for a periodic orbit, ``d0 = 0``, where d is constant)::

        x = (d3 + (1 + rho)(s d1 - c d2) + 0 * d0) / rho,  y = (c d4 + s d5) / rho,
        z = (2 d0 + c rho d1 + s rho d2) / rho
    """
    dd = require_shape("d", d, (6,))
    nu = np.atleast_1d(require_finite("nus", nus)).ravel()
    c, s = np.cos(nu), np.sin(nu)
    rho = 1.0 + e * c
    x = (dd[3] + (1 + rho) * (s * dd[1] - c * dd[2])) / rho
    y = (c * dd[4] + s * dd[5]) / rho
    z = (2 * dd[0] + c * rho * dd[1] + s * rho * dd[2]) / rho
    return np.stack([x, y, z], axis=1)


def ya_time_factors(nus: ArrayLike, drift: ArrayLike, orbit: LeaderOrbit
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Factors of the physical-time Yamanaka-Ankersen STM (thesis (2.33)-(2.36), (3.10)).

    For the unwrapped anomalies ``nus`` (n,) and their drift integrals ``drift`` (n,) counted
    from one common reference (``J = k^2 (t - t_ref)``), returns ``M = U(nu)^-1 Phi_nu(J)``
    and ``N = Phi_nu(J)^-1 U(nu)``, each (n, 6, 6), so that the transition of the physical
    thesis-LVLH state from ``t_b`` to ``t_a`` is ``Phi(t_a, t_b) = M[a] @ N[b]`` (any
    ``t_ref`` gives the same product, notes ch. 3 Sec. 3).
    """
    nu = np.atleast_1d(require_finite("nus", nus)).astype(float).ravel()
    J = np.broadcast_to(np.asarray(drift, float), nu.shape)
    M = np.empty((nu.size, 6, 6))
    N = np.empty((nu.size, 6, 6))
    for i in range(nu.size):
        F = ya_fundamental(nu[i], orbit.e, float(J[i]))
        U = scaling_matrix(nu[i], orbit)
        M[i] = np.linalg.solve(U, F)
        N[i] = np.linalg.solve(F, U)
    return M, N


def ya_time_stm(t: float, tau: float, nu_tau: float, orbit: LeaderOrbit) -> np.ndarray:
    """Physical-time STM ``Phi(t, tau) = U(nu_t)^-1 Phi_nu(t) Phi_nu(tau)^-1 U(nu_tau)`` of the
    thesis-LVLH state ``[rho, rho_dot]`` (notes ch. 3 Sec. 3), with ``nu_tau`` the leader's
    true anomaly at ``tau`` [s] and ``t`` [s] (either order)."""
    nu_t = orbit.nu_after(float(nu_tau), float(t) - float(tau))
    M, N = ya_time_factors([nu_t, float(nu_tau)], [orbit.k2 * (float(t) - float(tau)), 0.0],
                           orbit)
    return M[0] @ N[1]


def relative_acceleration_matrix(nu: ArrayLike, orbit: LeaderOrbit) -> np.ndarray:
    """Linearized Keplerian relative acceleration ``rho_ddot = A(nu) [rho, rho_dot]`` in the
    thesis LVLH frame, shape ``(n, 3, 6)`` for ``n`` anomalies ``nu`` [rad].

    Yamanaka-Ankersen (2002), eq. (1) (the equations whose solution is this module's STM),
    with ``omega = nu_dot``, ``omega_dot = nu_ddot`` and ``r`` the leader's radius:

        x_ddot =  2 omega z_dot + omega_dot z + (omega^2 - mu/r^3) x
        y_ddot = -(mu/r^3) y
        z_ddot = -2 omega x_dot - omega_dot x + (omega^2 + 2 mu/r^3) z
    """
    nus = np.atleast_1d(require_finite("nu", nu)).astype(float).ravel()
    e, k2 = orbit.e, orbit.k2
    rho = 1.0 + e * np.cos(nus)
    w = k2 * rho**2  # nu_dot
    wd = -2.0 * k2**2 * e * np.sin(nus) * rho**3  # nu_ddot
    m3 = orbit.mu / orbit.radius(nus) ** 3
    A = np.zeros((nus.size, 3, 6))
    A[:, 0, 0] = w**2 - m3
    A[:, 0, 2] = wd
    A[:, 0, 5] = 2.0 * w
    A[:, 1, 1] = -m3
    A[:, 2, 0] = -wd
    A[:, 2, 2] = w**2 + 2.0 * m3
    A[:, 2, 3] = -2.0 * w
    return A
