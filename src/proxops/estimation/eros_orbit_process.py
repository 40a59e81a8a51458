"""The orbit filter's RK4 process on all sigma points without per-point allocation.

:func:`f_orb_batch_rk4_fused` computes what :func:`proxops.estimation.eros_filters.
f_orb_batch_rk4` computes (one classical Runge-Kutta 4 step of the MEE GVE, notes 1.3, with
the estimated degree 2..n_max field rotating with the asteroid, ``FilterTuning.orbit_process
= "rk4"``), equal to round-off, in about a third of the time at degree 6:

* the asteroid's DCM at the three stage times ``t, t + dt/2, t + dt`` once per call (not per
  point and stage), the solid harmonics, coefficients and rates in work arrays made once per
  call, positions and the GVE as floats (no temporary arrays);
* the sigma points whose MEE part equals the mean's (with the lower Cholesky factor, the
  columns >= 6 of the square root leave rows 0-5 unchanged: 2 (n - 6) of the 2 n + 1 points)
  share the mean's position and velocity at stage 1, where their field differs only through
  ``C, S``, which enter the acceleration linearly (:func:`~proxops.astro.gravity_sh.
  sh_acceleration_partials`): their stage-1 rate costs a 3 x (n - 6) product, not a field
  evaluation. Stages 2-4 start from MEE that differ and are evaluated in full.

``f_orb_batch_rk4`` stays the reference (the generic UKF's ``predict`` and the tests use it).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from proxops.astro.gravity_sh import sh_acceleration_into, sh_acceleration_partials
from proxops.astro.mee import mee_rate_terms, rv_from_mee_terms
from proxops.astro.rotations import mat3_vec_xyz, mat3t_vec_xyz
from proxops.astro.smallbody.environment import asteroid_dcm

__all__ = ["f_orb_batch_rk4_fused", "fill_cs_into", "same_mee"]


@nb.njit(cache=True)
def fill_cs_into(row, off, cidx, sidx, C, S):
    """Write the coefficients ``row[off:]`` (layout of ``coefficient_layout``) into ``C, S``."""
    for i in range(cidx.shape[0]):
        C[cidx[i, 0], cidx[i, 1]] = row[off + i]
    o = off + cidx.shape[0]
    for i in range(sidx.shape[0]):
        S[sidx[i, 0], sidx[i, 1]] = row[o + i]


@nb.njit(cache=True)
def same_mee(X, k, j):
    """True when sigma rows ``k`` and ``j`` have the same MEE part (columns 0-5)."""
    for i in range(6):
        if X[k, i] != X[j, i]:
            return False
    return True


@nb.njit(cache=True)
def _rate_from_field(m, cL, sL, mu, r, v, R_IA, a_A, u_O, out):
    """GVE rate (2.8) at the MEE ``m`` (position ``r``, velocity ``v`` in I) under the field
    acceleration ``a_A`` (frame A, rotated back by ``R_IA^T``) plus the command ``u_O``."""
    ax, ay, az = mat3t_vec_xyz(R_IA, a_A[0], a_A[1], a_A[2])
    # RTN axes (6.2)-(6.3): i = r/|r|, k = r x v/|r x v|, j = k x i
    rn = np.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    ix, iy, iz = r[0] / rn, r[1] / rn, r[2] / rn
    hx = r[1] * v[2] - r[2] * v[1]
    hy = r[2] * v[0] - r[0] * v[2]
    hz = r[0] * v[1] - r[1] * v[0]
    hn = np.sqrt(hx * hx + hy * hy + hz * hz)
    kx, ky, kz = hx / hn, hy / hn, hz / hn
    jx, jy, jz = ky * iz - kz * iy, kz * ix - kx * iz, kx * iy - ky * ix
    mee_rate_terms(m[0], m[1], m[2], m[3], m[4], cL, sL, mu,
                   ix * ax + iy * ay + iz * az + u_O[0],
                   jx * ax + jy * ay + jz * az + u_O[1],
                   kx * ax + ky * ay + kz * az + u_O[2], out)


@nb.njit(cache=True)
def _state(m, mu, r, v):
    """Position and velocity of the MEE ``m`` into ``r, v``; returns ``cos L, sin L``."""
    cL, sL = np.cos(m[5]), np.sin(m[5])
    r[0], r[1], r[2], v[0], v[1], v[2] = rv_from_mee_terms(m[0], m[1], m[2], m[3], m[4], cL,
                                                           sL, mu)
    return cL, sL


@nb.njit(cache=True)
def _rate(m, R_IA, u_O, mu, radius, C, S, n_max, V, W, r, v, a_A, out):
    """The MEE rate of ``_orb_rate`` (the degree 2..n_max field at the DCM ``R_IA``) into
    ``out``, with every intermediate in the caller's work arrays."""
    cL, sL = _state(m, mu, r, v)
    xa, ya, za = mat3_vec_xyz(R_IA, r[0], r[1], r[2])  # the position in A
    a_A[0], a_A[1], a_A[2] = sh_acceleration_into(xa, ya, za, mu, radius, C, S, 2, n_max, V, W)
    _rate_from_field(m, cL, sL, mu, r, v, R_IA, a_A, u_O, out)


@nb.njit(cache=True)
def f_orb_batch_rk4_fused(X, t, dt, u_O, mu, radius, omega, phase, cidx, sidx, n_max):
    """Orbit-filter RK4 process on every sigma row of ``X`` (same arguments and result as
    ``f_orb_batch_rk4``, to round-off; see the module docstring)."""
    Y = X.copy()
    h = 0.5 * dt
    R0 = asteroid_dcm(t, omega, phase)
    Rh = asteroid_dcm(t + h, omega, phase)
    R1 = asteroid_dcm(t + dt, omega, phase)
    V = np.zeros((n_max + 2, n_max + 2))
    W = np.zeros((n_max + 2, n_max + 2))
    C = np.zeros((n_max + 1, n_max + 1))
    S = np.zeros((n_max + 1, n_max + 1))
    r, v, a_A = np.empty(3), np.empty(3), np.empty(3)
    k1, k2, k3, k4, m = np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    # stage 1 of the rows sharing row 0's MEE: a_A = G [C; S] at row 0's position
    r0, v0 = np.empty(3), np.empty(3)
    cL0, sL0 = _state(X[0, 0:6], mu, r0, v0)
    rA0 = R0 @ r0
    G = sh_acceleration_partials(rA0, mu, radius, cidx, sidx)
    ncoef = G.shape[1]
    for k in range(X.shape[0]):
        x = X[k]
        fill_cs_into(x, 6, cidx, sidx, C, S)
        if k > 0 and same_mee(X, k, 0):
            for i in range(3):
                acc = 0.0
                for j in range(ncoef):
                    acc += G[i, j] * x[6 + j]
                a_A[i] = acc
            _rate_from_field(x[0:6], cL0, sL0, mu, r0, v0, R0, a_A, u_O, k1)
        else:
            _rate(x[0:6], R0, u_O, mu, radius, C, S, n_max, V, W, r, v, a_A, k1)
        for i in range(6):
            m[i] = x[i] + h * k1[i]
        _rate(m, Rh, u_O, mu, radius, C, S, n_max, V, W, r, v, a_A, k2)
        for i in range(6):
            m[i] = x[i] + h * k2[i]
        _rate(m, Rh, u_O, mu, radius, C, S, n_max, V, W, r, v, a_A, k3)
        for i in range(6):
            m[i] = x[i] + dt * k3[i]
        _rate(m, R1, u_O, mu, radius, C, S, n_max, V, W, r, v, a_A, k4)
        for i in range(6):
            Y[k, i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return Y
