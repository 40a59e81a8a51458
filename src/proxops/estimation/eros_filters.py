"""The two adaptive UKFs of the Eros navigation (thesis Sec. 6.2.2-6.2.3, notes 2.3-2.5).

* :class:`OrbitFilter` - 27 states for ``n_orb = 4``: ``[p, f, g, h, k, L]`` then the
  normalized ``C_nm`` (n = 2..n_orb, m = 0..n) then ``S_nm`` (m >= 1), lexicographic (6.11)-(6.12).
  Process (6.13)-(6.14): one forward-Euler step of the MEE GVE with the estimated field
  (degrees 2..n_orb, rotating with the asteroid, evaluated at the step's start) and the known
  command ``u`` (RTN); the coefficients are constant; no Sun, no SRP (the thesis's GNC model).
  ``FilterTuning.orbit_process = "rk4"`` (the default since session 13; ``"euler"`` is the
  thesis's): one Runge-Kutta 4 step instead, the field rotating within the step
  (:func:`f_orb_batch_rk4`; the compiled step runs the same step through the
  allocation-free kernel of :mod:`proxops.estimation.eros_orbit_process`, equal to
  round-off).
  Measurements (6.15)-(6.22): pixels and ranges of up to 3 landmarks known in A, with the
  attitude taken from the attitude filter (``rho^C = R_B^C R(sigma_BI) rho^I``).
  The filter predicts the pixel *without* the floor of (6.21) and subtracts its mean 0.5 px:
  with sigma points only ~0.5 m apart the floor would make them identical (notes P33); the
  floor's quantization variance 1/12 px^2 is added to the 0.25 px^2 of Table 6.2.
* :class:`AttitudeFilter` - 14 states ``[sigma_BI, omega_B, C20, C21, C22, S21, S22, bias]``
  (6.23). Process (6.25)-(6.26): forward Euler of (2.89) and Euler's equation with the
  five-mass gravity-gradient torque (2.93) in the point mass + estimated degree-2 field at the
  orbit filter's position; measurements (6.27)-(6.28): ``[sigma_star; omega_B + bias]``.
  The MRP mean is switched to the shadow set when ``|sigma| > 1``, its covariance block mapped
  by ``J_s = 2 s s^T/|s|^4 - I/|s|^2``, and the star-tracker MRP is compared in the set nearer
  the prediction (notes P34; the thesis does not discuss it).

The exchange of Algorithm 5 (notes 2.5): the orbit filter gives the position to the attitude
filter, the attitude filter its orientation to the orbit filter, and :func:`sync_gravity`
copies the degree-2 means between them (``att_to_orb`` is the thesis's literal step 10;
covariances are left unchanged, notes P20).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numba as nb
import numpy as np

from proxops.astro.gravity_sh import sh_acceleration
from proxops.astro.mee import mee_rate, rtn_dcm, rv_from_mee
from proxops.astro.mrp import dcm_from_mrp, mrp_kinematics_matrix
from proxops.astro.smallbody.environment import asteroid_dcm
from proxops.astro.smallbody.spacecraft import gravity_gradient_torque
from proxops.estimation.eros_orbit_process import f_orb_batch_rk4_fused, fill_cs_into, same_mee
from proxops.estimation.sensors import R_B_TO_C
from proxops.estimation.ukf import UnscentedKalmanFilter
from proxops.validation import InputError, require_choice

__all__ = [
    "ORBIT_PROCESS_MODES",
    "STAR_NOISE_MODES",
    "SYNC_MODES",
    "AttitudeFilter",
    "FilterTuning",
    "OrbitFilter",
    "coefficient_layout",
    "f_att_batch",
    "f_orb_batch",
    "f_orb_batch_rk4",
    "g_att_batch",
    "g_orb_batch",
    "star_noise_scale",
    "sync_gravity",
]


def coefficient_layout(n_max: int) -> tuple[np.ndarray, np.ndarray]:
    """``(n, m)`` of the estimated ``C`` (m = 0..n) and ``S`` (m = 1..n) for n = 2..n_max."""
    c = [(n, m) for n in range(2, n_max + 1) for m in range(n + 1)]
    s = [(n, m) for n in range(2, n_max + 1) for m in range(1, n + 1)]
    return np.array(c, dtype=np.int64).reshape(-1, 2), np.array(s, dtype=np.int64).reshape(-1, 2)


R_B_TO_C_NB = np.ascontiguousarray(R_B_TO_C)
SYNC_MODES = ("att_to_orb", "orb_to_att", "orb_to_att_cov", "none")
STAR_NOISE_MODES = ("mapped", "fixed")
ORBIT_PROCESS_MODES = ("euler", "rk4")
"""Degree-2 exchange modes of :func:`sync_gravity`."""


@nb.njit(cache=True)
def _fill_cs(row, off, cidx, sidx, n_max):
    C = np.zeros((n_max + 1, n_max + 1))
    S = np.zeros((n_max + 1, n_max + 1))
    fill_cs_into(row, off, cidx, sidx, C, S)
    return C, S


@nb.njit(cache=True)
def f_orb_batch(X, t, dt, u_O, mu, radius, omega, phase, cidx, sidx, n_max):
    """Orbit-filter process (6.13)-(6.14) on every sigma-point row of ``X``."""
    Y = X.copy()
    R_IA = asteroid_dcm(t, omega, phase)
    for k in range(X.shape[0]):
        mee = X[k, 0:6]
        C, S = _fill_cs(X[k], 6, cidx, sidx, n_max)
        r, v = rv_from_mee(mee, mu)
        a_I = R_IA.T @ sh_acceleration(R_IA @ r, mu, radius, C, S, 2, n_max)
        rate = mee_rate(mee, mu, rtn_dcm(r, v) @ a_I + u_O)
        for i in range(6):
            Y[k, i] = mee[i] + dt * rate[i]
    return Y


@nb.njit(cache=True)
def _orb_rate(mee, t, u_O, mu, radius, omega, phase, C, S, n_max):
    """MEE rate (the GVE, notes 1.3) with the degree 2..n_max field rotating with the
    asteroid, evaluated at time ``t``, and the command ``u_O`` (RTN)."""
    R_IA = asteroid_dcm(t, omega, phase)
    r, v = rv_from_mee(mee, mu)
    a_I = R_IA.T @ sh_acceleration(R_IA @ r, mu, radius, C, S, 2, n_max)
    return mee_rate(mee, mu, rtn_dcm(r, v) @ a_I + u_O)


@nb.njit(cache=True)
def f_orb_batch_rk4(X, t, dt, u_O, mu, radius, omega, phase, cidx, sidx, n_max):
    """Orbit-filter process by one classical Runge-Kutta 4 step of the same GVE (the field
    and the asteroid's rotation evaluated at each stage's time, the command held over the
    step): ``FilterTuning.orbit_process = "rk4"`` (the default), beside the thesis's forward
    Euler (6.13), whose field is the one at the step's start."""
    Y = X.copy()
    h = 0.5 * dt
    for k in range(X.shape[0]):
        m0 = X[k, 0:6].copy()
        C, S = _fill_cs(X[k], 6, cidx, sidx, n_max)
        k1 = _orb_rate(m0, t, u_O, mu, radius, omega, phase, C, S, n_max)
        k2 = _orb_rate(m0 + h * k1, t + h, u_O, mu, radius, omega, phase, C, S, n_max)
        k3 = _orb_rate(m0 + h * k2, t + h, u_O, mu, radius, omega, phase, C, S, n_max)
        k4 = _orb_rate(m0 + dt * k3, t + dt, u_O, mu, radius, omega, phase, C, S, n_max)
        for i in range(6):
            Y[k, i] = m0[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return Y


@nb.njit(cache=True)
def g_orb_batch(X, t, lmk_A, sigma_BI, focal, pixel_width, mu, omega, phase, pixel_offset):
    """Orbit-filter measurements (6.16)-(6.22): ``[u_1, v_1, ..., u_l, v_l, rho_1..rho_l]``."""
    nl = lmk_A.shape[0]
    Z = np.empty((X.shape[0], 3 * nl))
    R_IA = asteroid_dcm(t, omega, phase)
    R_IC = R_B_TO_C_NB @ dcm_from_mrp(sigma_BI)
    for k in range(X.shape[0]):
        if k > 0 and same_mee(X, k, 0):  # the same position: the same measurements
            Z[k] = Z[0]
            continue
        r, _ = rv_from_mee(X[k, 0:6], mu)
        for q in range(nl):
            rho = r - R_IA.T @ lmk_A[q]
            c = R_IC @ rho
            Z[k, 2 * q] = focal * c[0] / c[2] / pixel_width - pixel_offset
            Z[k, 2 * q + 1] = focal * c[1] / c[2] / pixel_width - pixel_offset
            Z[k, 2 * nl + q] = np.sqrt(rho[0] ** 2 + rho[1] ** 2 + rho[2] ** 2)
    return Z


@nb.njit(cache=True)
def f_att_batch(X, t, dt, r_I, T_u, J, J_inv, offsets, masses, mu, radius, omega, phase,
                C_known, S_known):
    """Attitude-filter process (6.25)-(6.26) on every sigma-point row of ``X``.

    The gravity-gradient torque (2.93) uses the point mass, the estimated degree 2 (states
    6-10) and the known (not estimated) coefficients of degree 3..``C_known.shape[0] - 1``
    (``C_known`` 3x3: degree 2 only, the thesis's model)."""
    Y = X.copy()
    R_IA = asteroid_dcm(t, omega, phase)
    n_max = C_known.shape[0] - 1
    C = C_known.copy()
    S = S_known.copy()
    C[0, 0] = 1.0
    for k in range(X.shape[0]):
        s = X[k, 0:3]
        w = X[k, 3:6]
        C[2, 0], C[2, 1], C[2, 2] = X[k, 6], X[k, 7], X[k, 8]
        S[2, 1], S[2, 2] = X[k, 9], X[k, 10]
        T = gravity_gradient_torque(r_I, dcm_from_mrp(s), R_IA, offsets, masses, mu, radius,
                                    C, S, n_max)
        ds = mrp_kinematics_matrix(s) @ w
        dw = J_inv @ (T + T_u - np.cross(w, J @ w))
        for i in range(3):
            Y[k, i] = s[i] + dt * ds[i]
            Y[k, 3 + i] = w[i] + dt * dw[i]
    return Y


@nb.njit(cache=True)
def g_att_batch(X):
    """Attitude-filter measurements (6.27)-(6.28): ``[sigma_BI; omega_B + bias]``."""
    Z = np.empty((X.shape[0], 6))
    for k in range(X.shape[0]):
        for i in range(3):
            Z[k, i] = X[k, i]
            Z[k, 3 + i] = X[k, 3 + i] + X[k, 11 + i]
    return Z


# --- compiled UKF steps (the same algebra as proxops.estimation.ukf / unscented, fused) -------
@nb.njit(cache=True)
def _cholesky(A):
    """Lower Cholesky factor of the symmetrized ``A``; ok = False if not positive definite."""
    n = A.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        d = 0.5 * (A[j, j] + A[j, j])
        for k in range(j):
            d -= L[j, k] * L[j, k]
        if not d > 0.0:
            return L, False
        L[j, j] = np.sqrt(d)
        for i in range(j + 1, n):
            v = 0.5 * (A[i, j] + A[j, i])
            for k in range(j):
                v -= L[i, k] * L[j, k]
            L[i, j] = v / L[j, j]
    return L, True


@nb.njit(cache=True)
def _points(x, P, spread):
    n = x.shape[0]
    L, ok = _cholesky(P)
    X = np.empty((2 * n + 1, n))
    X[0] = x
    for i in range(n):
        for j in range(n):
            c = spread * L[j, i]
            X[1 + i, j] = x[j] + c
            X[1 + n + i, j] = x[j] - c
    return X, ok


@nb.njit(cache=True)
def _moments(Y, wi, tail):
    D = Y[1:] - Y[0]
    m = wi * D.sum(axis=0)
    P = wi * (D.T @ D) + tail * np.outer(m, m)
    return Y[0] + m, P, D, m


@nb.njit(cache=True)
def _update(x, P, Q, X, Z, z, Rm, wi, tail, eta, adapt):
    _, _, DX, mX = _moments(X, wi, tail)
    zp, Pzz, DZ, mZ = _moments(Z, wi, tail)
    Pzz = Pzz + Rm
    Pxz = wi * (DX.T @ DZ) + tail * np.outer(mX, mZ)
    K = np.linalg.solve(Pzz, Pxz.T).T
    nu = z - zp
    corr = K @ nu
    x = x + corr
    P = P - Pxz @ K.T
    P = 0.5 * (P + P.T)
    # Algorithm 4 step 9, Q = (1 - eta) w w^T + eta Q, on the entries (i, j) with
    # adapt[i] and adapt[j] both set; the others keep their fixed value
    Qn = (1.0 - eta) * np.outer(corr, corr) + eta * Q
    n = x.shape[0]
    for i in range(n):
        for j in range(n):
            if not (adapt[i] and adapt[j]):
                Qn[i, j] = Q[i, j]
    return x, P, Qn, nu


@nb.njit(cache=True)
def orbit_ukf_step(x, P, Q, spread, wi, tail, eta, t0, dt, u_O, mu, radius, omega, phase,
                   cidx, sidx, n_max, z, lmk_A, sigma_BI, focal, pixel_width, pixel_offset,
                   Rdiag, adapt, rk4=False):
    """One compiled orbit-UKF step (Algorithm 4): status 0 ok, 1/2 = covariance not PD before
    the prediction / the update (the caller repairs and retries). ``adapt`` (bool, n): the
    states whose process noise step 9 adapts; ``rk4``: the process by
    :func:`~proxops.estimation.eros_orbit_process.f_orb_batch_rk4_fused` (equal to
    :func:`f_orb_batch_rk4` to round-off) instead of the forward Euler :func:`f_orb_batch`."""
    X, ok = _points(x, P, spread)
    if not ok:
        return x, P, Q, np.zeros(z.shape[0]), 1
    if rk4:
        Y = f_orb_batch_rk4_fused(X, t0, dt, u_O, mu, radius, omega, phase, cidx, sidx, n_max)
    else:
        Y = f_orb_batch(X, t0, dt, u_O, mu, radius, omega, phase, cidx, sidx, n_max)
    x1, P1, _, _ = _moments(Y, wi, tail)
    P1 = P1 + Q
    if z.shape[0] == 0:
        return x1, P1, Q, np.zeros(0), 0
    X2, ok = _points(x1, P1, spread)
    if not ok:
        return x1, P1, Q, np.zeros(z.shape[0]), 2
    Z = g_orb_batch(X2, t0 + dt, lmk_A, sigma_BI, focal, pixel_width, mu, omega, phase,
                    pixel_offset)
    x2, P2, Q2, nu = _update(x1, P1, Q, X2, Z, z, np.diag(Rdiag), wi, tail, eta, adapt)
    return x2, P2, Q2, nu, 0


@nb.njit(cache=True)
def attitude_ukf_step(x, P, Q, spread, wi, tail, eta, t0, dt, r_I, T_u, J, J_inv, offsets,
                      masses, mu, radius, omega, phase, z, Rdiag, adapt, C_known, S_known,
                      star_map=True):
    """One compiled attitude-UKF step; the star-tracker MRP is taken in the set nearer the
    predicted one (notes P34). ``star_map``: the star-tracker variance ``Rdiag[0:3]`` (of
    the noise MRP ``d``) is mapped to the measured MRP at the predicted attitude,
    ``(1 + |sigma|^2)^2 Rdiag[0:3]`` (:func:`star_noise_scale`). Status as
    :func:`orbit_ukf_step`."""
    X, ok = _points(x, P, spread)
    if not ok:
        return x, P, Q, np.zeros(6), 1
    Y = f_att_batch(X, t0, dt, r_I, T_u, J, J_inv, offsets, masses, mu, radius, omega,
                    phase, C_known, S_known)
    x1, P1, _, _ = _moments(Y, wi, tail)
    P1 = P1 + Q
    X2, ok = _points(x1, P1, spread)
    if not ok:
        return x1, P1, Q, np.zeros(6), 2
    zz = z.copy()
    s2 = z[0] ** 2 + z[1] ** 2 + z[2] ** 2
    if s2 > 0.0:
        d0 = 0.0
        d1 = 0.0
        for i in range(3):
            d0 += (z[i] - x1[i]) ** 2
            d1 += (-z[i] / s2 - x1[i]) ** 2
        if d1 < d0:
            for i in range(3):
                zz[i] = -z[i] / s2
    Z = g_att_batch(X2)
    Rm = np.diag(Rdiag)
    if star_map:
        f = star_noise_scale(x1[0:3])
        for i in range(3):
            Rm[i, i] *= f
    x2, P2, Q2, nu = _update(x1, P1, Q, X2, Z, zz, Rm, wi, tail, eta, adapt)
    return x2, P2, Q2, nu, 0


@nb.njit(cache=True)
def star_noise_scale(sigma):
    """Variance factor ``(1 + |sigma|^2)^2`` of a small MRP composed onto ``sigma``.

    The star tracker returns ``sigma (+) d`` with ``d = e tan(dtheta / 4)`` (2.86), (2.88).
    To first order in ``d``, ``sigma (+) d = sigma + B(sigma) d`` with the MRP kinematics
    matrix ``B = (1 - |s|^2) I + 2 [s x] + 2 s s^T`` (2.89, ``sigma_dot = B omega / 4`` and
    ``d = dtheta / 4``), and ``B B^T = (1 + |s|^2)^2 I``: an isotropic noise of variance
    ``v`` per component in ``d`` is an isotropic noise of variance ``(1 + |s|^2)^2 v`` in the
    measured MRP (1 at ``sigma = 0``, 4 on the shadow-switching sphere ``|sigma| = 1``).
    """
    s2 = sigma[0] ** 2 + sigma[1] ** 2 + sigma[2] ** 2
    return (1.0 + s2) ** 2


def _repair(P: np.ndarray) -> np.ndarray:
    d, V = np.linalg.eigh(0.5 * (P + P.T))
    d = np.maximum(d, 1e-14 * max(float(d.max()), 1e-300))
    return (V * d) @ V.T


@dataclass(frozen=True)
class FilterTuning:
    """UKF weights and the (unspecified by the thesis, notes P22-P23) priors.

    All sigmas are 1-sigma; the initial process noise is ``q0_scale`` times the prior
    covariance (diagonal).
    """

    theta: float = 1e-3
    beta: float = 2.0
    eta: float = 0.98
    sigma_position: float = 20.0
    """Initial position uncertainty [m], mapped into p, f, g, h, k, L."""
    sigma_coefficient: float = 0.05
    """Initial uncertainty of every normalized SH coefficient (mean 0: unknown field)."""
    sigma_mrp: float = 1e-4
    sigma_rate: float = 1e-6
    """[rad/s]"""
    sigma_bias: float = 10.0 * np.pi / (180 * 3600)
    """[rad/s] (10 deg/h)"""
    q0_scale: float = 1e-8
    pixel_sigma: float = 0.5
    range_sigma: float = 5.0
    pixel_floor_variance: float = 1.0 / 12.0
    star_variance: float = float(np.tan(10.0 * np.pi / (180 * 3600) / 4) ** 2 / 3)
    gyro_sigma: float = 0.05 * np.pi / (180 * 3600)
    star_noise: str = "mapped"
    """The attitude filter's star-tracker variance: ``mapped`` (default) is ``star_variance``
    (of the noise MRP ``d`` of (2.86)) carried to the measured MRP at the predicted attitude,
    ``(1 + |sigma|^2)^2 star_variance`` (:func:`star_noise_scale`); ``fixed`` uses
    ``star_variance`` itself at every attitude (up to 4x too small a variance near
    ``|sigma| = 1``; the earlier code; docs/RESULTS.md)."""
    adapt_orbit: str = "all"
    """Which process-noise entries Algorithm 4 step 9 adapts in the orbit filter: ``all``
    (the thesis) or ``dynamics`` (the MEE block only; the coefficients keep the fixed
    ``q0_constant_scale`` noise)."""
    adapt_attitude: str = "dynamics"
    """The same for the attitude filter: ``dynamics`` (default: MRP and rate adapted; the
    degree-2 coefficients and the gyro bias, constants of the process model (6.26), keep the
    fixed ``q0_constant_scale`` noise) or ``all`` (the thesis's literal Algorithm 4, which
    lets the rate / bias split random-walk and diverge; docs/RESULTS.md)."""
    q0_constant_scale: float = 0.0
    """Fixed process noise of the constant states of a ``dynamics``-adapted filter, as a
    fraction of their prior variance (0: constants, as in (6.14) and (6.26))."""
    orbit_process: str = "rk4"
    """Integration of the orbit filter's process model over its 36-s step: ``rk4`` (default
    since session 13 of issue 13: one Runge-Kutta 4 step, the field rotating within the step;
    :func:`f_orb_batch_rk4`) or ``euler`` (one forward-Euler step, the thesis's (6.13), the
    field and the asteroid's rotation taken at the step's start; the default until then:
    its field at the step's start biases S22 by 2.5-4.5 pp, docs/RESULTS.md, S22;
    ``examples/eros_thesis_navigation.toml`` runs it)."""

    def __post_init__(self) -> None:
        for name in ("adapt_orbit", "adapt_attitude"):
            require_choice(name, getattr(self, name), ("all", "dynamics"))
        require_choice("star_noise", self.star_noise, STAR_NOISE_MODES)
        require_choice("orbit_process", self.orbit_process, ORBIT_PROCESS_MODES)
        for f in fields(self):  # strict: a boolean or a string is not a number
            if f.name in ("adapt_orbit", "adapt_attitude", "star_noise", "orbit_process"):
                continue
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InputError(f.name, v, "must be a finite number")
            object.__setattr__(self, f.name, float(v))
        for name in ("q0_scale", "pixel_floor_variance", "q0_constant_scale"):
            if getattr(self, name) < 0:
                raise InputError(name, getattr(self, name), "must be >= 0")
        for name in ("theta", "sigma_position", "sigma_coefficient", "sigma_mrp", "sigma_rate",
                     "sigma_bias", "pixel_sigma", "range_sigma", "star_variance",
                     "gyro_sigma"):
            if not getattr(self, name) > 0:
                raise InputError(name, getattr(self, name), "must be > 0")
        if not 0 <= self.eta <= 1:
            raise InputError("eta", self.eta, "must be in [0, 1]")


def _process_noise(var: np.ndarray, n_dynamic: int, mode: str, tu: FilterTuning
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Initial process noise (diagonal) and the adapted-state mask of a filter whose first
    ``n_dynamic`` states have dynamics and the rest are constants of the process model."""
    n = var.shape[0]
    if mode == "all":
        return np.diag(var * tu.q0_scale), np.ones(n, dtype=bool)
    q = var * tu.q0_scale
    q[n_dynamic:] = var[n_dynamic:] * tu.q0_constant_scale
    adapt = np.zeros(n, dtype=bool)
    adapt[:n_dynamic] = True
    return np.diag(q), adapt


class OrbitFilter:
    """Orbit UKF of ``(n_max + 1)^2 + 2`` states (27 for the thesis's ``n_max = 4``; see the
    module docstring).

    A degree ``n_max > 4`` (``NavigationConfig.n_orbit_filter``) extends the thesis's filter
    consistently: the state takes the extra ``C_nm``, ``S_nm`` (n = 5..n_max, 38 states at 5,
    51 at 6) in the same lexicographic layout, each with the prior ``N(0,
    sigma_coefficient^2)`` of the degree 2-4 ones (0.05: the unknown field), the initial
    process noise ``q0_scale`` times that prior, and Algorithm 4's adaptation of the process
    noise on the same entries as the other coefficients (``adapt_orbit``); the process and
    measurement models are the same functions with the field to degree ``n_max``.

    Parameters
    ----------
    mee0 : ndarray (6,)
        Initial MEE estimate.
    mu, radius : float
        Known gravitational parameter [m^3/s^2] and reference radius [m].
    omega, phase : float
        Known asteroid rotation (6.1).
    n_max : int
        Estimated degree (thesis 4; 2..15). The scenarios pass
        ``NavigationConfig.n_orbit_filter`` (default 6 since session 13 of issue 13).
    coefficients0 : ndarray or None
        Initial coefficient means (default 0: unknown gravity).
    """

    def __init__(self, mee0: np.ndarray, mu: float, radius: float, omega: float, phase: float,
                 tuning: FilterTuning | None = None, n_max: int = 4,
                 coefficients0: np.ndarray | None = None, camera_focal: float = 0.3,
                 pixel_width: float = 75.8e-6) -> None:
        if not isinstance(n_max, (int, np.integer)) or not 2 <= n_max <= 15:
            raise InputError("n_orb", n_max, "must be an integer in [2, 15]")
        self.tuning = tu = tuning if tuning is not None else FilterTuning()
        self.n_max = int(n_max)
        self.cidx, self.sidx = coefficient_layout(self.n_max)
        nc = self.cidx.shape[0] + self.sidx.shape[0]
        self.n = 6 + nc
        x0 = np.zeros(self.n)
        x0[:6] = mee0
        if coefficients0 is not None:
            x0[6:] = coefficients0
        p = mee0[0]
        d = tu.sigma_position / p
        var = np.concatenate([[tu.sigma_position ** 2], np.full(5, d * d),
                              np.full(nc, tu.sigma_coefficient ** 2)])
        Q0, adapt = _process_noise(var, 6, tu.adapt_orbit, tu)
        self.ukf = UnscentedKalmanFilter(x0, np.diag(var), Q0, theta=tu.theta, beta=tu.beta,
                                         eta=tu.eta, adapt=adapt)
        self.mu, self.radius, self.omega, self.phase = mu, radius, omega, phase
        self.focal, self.pixel_width = camera_focal, pixel_width

    @property
    def x(self) -> np.ndarray:
        return self.ukf.x

    @property
    def P(self) -> np.ndarray:
        return self.ukf.P

    def position(self) -> np.ndarray:
        """Estimated inertial position [m]."""
        return rv_from_mee(self.ukf.x[:6], self.mu)[0]

    def field(self, degree: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Estimated coefficient means as ``(C, S)`` arrays of shape (d + 1, d + 1).

        Entries up to ``degree`` (default: the filter's ``n_max``) that the filter estimates;
        the others (the point mass C00 included) are zero.
        """
        d = self.n_max if degree is None else min(int(degree), self.n_max)
        C, S = np.zeros((d + 1, d + 1)), np.zeros((d + 1, d + 1))
        nc = len(self.cidx)
        for (n, m), val in zip(self.cidx, self.ukf.x[6:6 + nc]):
            if n <= d:
                C[n, m] = val
        for (n, m), val in zip(self.sidx, self.ukf.x[6 + nc:]):
            if n <= d:
                S[n, m] = val
        return C, S

    def coefficients(self) -> dict[tuple[int, int], tuple[str, float, float]]:
        """``{(C|S, n, m): (mean, 1-sigma)}`` of the estimated field."""
        out = {}
        sd = np.sqrt(np.diag(self.ukf.P))
        for i, (n, m) in enumerate(self.cidx):
            out[("C", int(n), int(m))] = (self.ukf.x[6 + i], sd[6 + i])
        o = 6 + self.cidx.shape[0]
        for i, (n, m) in enumerate(self.sidx):
            out[("S", int(n), int(m))] = (self.ukf.x[o + i], sd[o + i])
        return out

    def predict(self, t: float, dt: float, u_O: np.ndarray) -> None:
        """Process step from ``t`` over ``dt`` with the command ``u_O`` (RTN, m/s^2)."""
        f = f_orb_batch_rk4 if self.tuning.orbit_process == "rk4" else f_orb_batch
        self.ukf.predict(f, float(t), float(dt), np.asarray(u_O, float), self.mu,
                         self.radius, self.omega, self.phase, self.cidx, self.sidx, self.n_max)

    def update(self, t: float, z: np.ndarray, landmarks_A: np.ndarray,
               sigma_BI: np.ndarray) -> None:
        """Measurement step at ``t``: ``z = [pixels (2l), ranges (l)]`` of the landmarks."""
        nl = landmarks_A.shape[0]
        if nl == 0:
            return
        tu = self.tuning
        R = np.diag(np.concatenate([np.full(2 * nl, tu.pixel_sigma ** 2
                                            + tu.pixel_floor_variance),
                                    np.full(nl, tu.range_sigma ** 2)]))
        self.ukf.update(z, g_orb_batch, R, float(t), np.ascontiguousarray(landmarks_A),
                        np.asarray(sigma_BI, float), self.focal, self.pixel_width, self.mu,
                        self.omega, self.phase, 0.5)

    def step(self, t0: float, dt: float, u_O: np.ndarray, z: np.ndarray | None = None,
             landmarks_A: np.ndarray | None = None, sigma_BI: np.ndarray | None = None
             ) -> np.ndarray:
        """Compiled :meth:`predict` + :meth:`update` (the measurement at ``t0 + dt``; ``z``
        None or empty: prediction only). Returns the innovation ``z - z'``."""
        tu = self.tuning
        w = self.ukf.weights
        if z is None or len(z) == 0:
            z = np.zeros(0)
            lmk = np.zeros((0, 3))
            s = np.zeros(3)
        else:
            z = np.asarray(z, float)
            if not np.all(np.isfinite(z)):
                raise InputError("z", z, "measurement must be finite (no NaN/inf)")
            lmk = np.ascontiguousarray(landmarks_A, dtype=float)
            s = np.asarray(sigma_BI, float)
        nl = lmk.shape[0]
        Rd = np.concatenate([np.full(2 * nl, tu.pixel_sigma ** 2 + tu.pixel_floor_variance),
                             np.full(nl, tu.range_sigma ** 2)])
        nu = _fast_step(self.ukf, lambda x, P, Q: orbit_ukf_step(
            x, P, Q, w.spread, w.wi, w.tail, self.ukf.eta, float(t0), float(dt),
            np.asarray(u_O, float), self.mu, self.radius, self.omega, self.phase, self.cidx,
            self.sidx, self.n_max, z, lmk, s, self.focal, self.pixel_width, 0.5, Rd,
            self.ukf.adapt, tu.orbit_process == "rk4"))
        self.ukf.innovation = nu
        return nu


def _fast_step(ukf, call):
    """Run a compiled step; repair a non-PD covariance (eigenvalue clip) once and retry."""
    for attempt in range(2):
        x, P, Q, nu, status = call(ukf.x, ukf.P, ukf.Q)
        if status == 0:
            ukf.x, ukf.P, ukf.Q = x, P, Q
            return nu
        ukf.repairs += 1
        if status == 1:
            ukf.P = _repair(ukf.P)
        else:  # the predicted covariance failed: keep the prediction, repair it, update again
            ukf.x, ukf.P = x, _repair(P)
            raise_on = attempt
    raise InputError("covariance", f"not positive definite after repair (try {raise_on})",
                     "the filter diverged")


def _mrp_near(z: np.ndarray, ref: np.ndarray) -> np.ndarray:
    s2 = z @ z
    if s2 > 0:
        sh = -z / s2
        if np.sum((sh - ref) ** 2) < np.sum((z - ref) ** 2):
            return sh
    return z


class AttitudeFilter:
    """14-state attitude UKF (see the module docstring)."""

    def __init__(self, sigma0: np.ndarray, omega0: np.ndarray, inertia: np.ndarray,
                 offsets_B: np.ndarray, masses: np.ndarray, mu: float, radius: float,
                 omega_A: float, phase: float, tuning: FilterTuning | None = None) -> None:
        self.tuning = tu = tuning if tuning is not None else FilterTuning()
        x0 = np.zeros(14)
        x0[0:3], x0[3:6] = sigma0, omega0
        var = np.concatenate([np.full(3, tu.sigma_mrp ** 2), np.full(3, tu.sigma_rate ** 2),
                              np.full(5, tu.sigma_coefficient ** 2),
                              np.full(3, tu.sigma_bias ** 2)])
        Q0, adapt = _process_noise(var, 6, tu.adapt_attitude, tu)
        self.ukf = UnscentedKalmanFilter(x0, np.diag(var), Q0, theta=tu.theta, beta=tu.beta,
                                         eta=tu.eta, adapt=adapt)
        self.J = np.ascontiguousarray(inertia, dtype=float)
        self.J_inv = np.linalg.inv(self.J)
        self.offsets = np.ascontiguousarray(offsets_B, dtype=float)
        self.masses = np.ascontiguousarray(masses, dtype=float)
        self.mu, self.radius, self.omega_A, self.phase = mu, radius, omega_A, phase
        self.R = np.diag(np.concatenate([np.full(3, tu.star_variance),
                                         np.full(3, tu.gyro_sigma ** 2)]))
        self.C_known = np.zeros((3, 3))
        self.S_known = np.zeros((3, 3))

    def measurement_noise(self, sigma: np.ndarray | None = None) -> np.ndarray:
        """The measurement covariance ``R`` (6 x 6) at the attitude ``sigma`` (default: the
        current mean): the star-tracker block mapped by :func:`star_noise_scale` when
        ``tuning.star_noise == "mapped"``, the gyro block ``gyro_sigma^2 I``."""
        R = self.R.copy()
        if self.tuning.star_noise == "mapped":
            s = self.ukf.x[0:3] if sigma is None else np.asarray(sigma, float)
            R[0:3, 0:3] *= star_noise_scale(np.ascontiguousarray(s))
        return R

    def set_known_field(self, C: np.ndarray | None, S: np.ndarray | None) -> None:
        """Known coefficients of degree 3..n added to the torque model (e.g. the orbit
        filter's degree 3-4 means); their degree 0-2 entries are ignored (point mass fixed,
        degree 2 estimated). None: degree 2 only (the thesis's (6.26))."""
        if C is None or S is None:
            self.C_known, self.S_known = np.zeros((3, 3)), np.zeros((3, 3))
            return
        C = np.array(C, dtype=float)
        S = np.array(S, dtype=float)
        if C.ndim != 2 or C.shape[0] != C.shape[1] or C.shape != S.shape or C.shape[0] < 3:
            raise InputError("C, S", (C.shape, S.shape), "must be equal square (n+1, n+1), n >= 2")
        if not (np.all(np.isfinite(C)) and np.all(np.isfinite(S))):
            raise InputError("C, S", "non-finite", "must be finite")
        C[:3, :] = 0.0
        S[:3, :] = 0.0
        self.C_known = np.ascontiguousarray(C)
        self.S_known = np.ascontiguousarray(S)

    @property
    def x(self) -> np.ndarray:
        return self.ukf.x

    @property
    def P(self) -> np.ndarray:
        return self.ukf.P

    def _switch(self) -> None:
        s = self.ukf.x[0:3]
        s2 = s @ s
        if s2 <= 1.0:
            return
        Js = 2.0 * np.outer(s, s) / s2 ** 2 - np.eye(3) / s2
        M = np.eye(14)
        M[0:3, 0:3] = Js
        self.ukf.x[0:3] = -s / s2
        self.ukf.P = M @ self.ukf.P @ M.T
        self.ukf.Q = M @ self.ukf.Q @ M.T

    def predict(self, t: float, dt: float, r_I: np.ndarray, T_u: np.ndarray) -> None:
        """Process step from ``t`` over ``dt`` with the position estimate ``r_I`` [m] and the
        commanded torque ``T_u`` (B, N m)."""
        self._switch()
        self.ukf.predict(f_att_batch, float(t), float(dt), np.asarray(r_I, float),
                         np.asarray(T_u, float), self.J, self.J_inv, self.offsets,
                         self.masses, self.mu, self.radius, self.omega_A, self.phase,
                         self.C_known, self.S_known)

    def step(self, t0: float, dt: float, r_I: np.ndarray, T_u: np.ndarray,
             sigma_star: np.ndarray, omega_gyro: np.ndarray) -> np.ndarray:
        """Compiled :meth:`predict` + :meth:`update`; returns the innovation."""
        z = np.concatenate([np.asarray(sigma_star, float), np.asarray(omega_gyro, float)])
        if not np.all(np.isfinite(z)):
            raise InputError("z", z, "measurement must be finite (no NaN/inf)")
        self._switch()
        w = self.ukf.weights
        Rd = np.ascontiguousarray(np.diag(self.R))
        nu = _fast_step(self.ukf, lambda x, P, Q: attitude_ukf_step(
            x, P, Q, w.spread, w.wi, w.tail, self.ukf.eta, float(t0), float(dt),
            np.asarray(r_I, float), np.asarray(T_u, float), self.J, self.J_inv, self.offsets,
            self.masses, self.mu, self.radius, self.omega_A, self.phase, z, Rd,
            self.ukf.adapt, self.C_known, self.S_known,
            self.tuning.star_noise == "mapped"))
        self.ukf.innovation = nu
        self._switch()
        return nu

    def update(self, sigma_star: np.ndarray, omega_gyro: np.ndarray) -> None:
        """Measurement step with the star tracker MRP and the gyro rate [rad/s]."""
        z = np.concatenate([_mrp_near(np.asarray(sigma_star, float), self.ukf.x[0:3]),
                            np.asarray(omega_gyro, float)])
        self.ukf.update(z, g_att_batch, self.measurement_noise())
        self._switch()


def share_torque_field(orbit: OrbitFilter, attitude: AttitudeFilter, degree: int) -> None:
    """Give the attitude filter the orbit filter's degree 3..``degree`` means as its known
    torque field (degree 2 stays estimated by the attitude filter; ``degree`` <= 2 does
    nothing, the thesis's (6.26) model)."""
    d = min(int(degree), orbit.n_max)
    if d > 2:
        attitude.set_known_field(*orbit.field(d))


def sync_gravity(orbit: OrbitFilter, attitude: AttitudeFilter, mode: str = "att_to_orb"
                 ) -> None:
    """Exchange the degree-2 estimates (Algorithm 5 step 10; notes P20).

    ``att_to_orb`` (the thesis's literal step 10) and ``orb_to_att`` copy the means and leave
    the covariances unchanged; ``orb_to_att_cov`` gives the attitude filter the orbit
    filter's degree-2 means *and* covariance block, with the cross-covariances to its other
    states set to zero (a reset of the parameter sub-state to the better, independent
    estimate: the block-diagonal matrix of two positive-definite blocks stays positive
    definite); ``none`` does nothing."""
    require_choice("sync", mode, SYNC_MODES)
    if mode == "none":
        return
    # orbit layout: C20, C21, C22 at 6..8; S21, S22 after all C's
    nc = orbit.cidx.shape[0]
    oi = [6, 7, 8, 6 + nc, 6 + nc + 1]
    ai = [6, 7, 8, 9, 10]
    if mode == "att_to_orb":
        orbit.ukf.x[oi] = attitude.ukf.x[ai]
    else:
        attitude.ukf.x[ai] = orbit.ukf.x[oi]
        if mode == "orb_to_att_cov":
            P = attitude.ukf.P
            P[ai, :] = 0.0
            P[:, ai] = 0.0
            P[np.ix_(ai, ai)] = orbit.ukf.P[np.ix_(oi, oi)]
