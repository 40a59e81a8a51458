"""Orbit and attitude guidance at 433 Eros (thesis eqs. (6.29)-(6.34), notes ch. 6 Sec. 3.1-3.2).

Orbit (6.29)-(6.31): the feed-forward ŭ = -[ă_grav,r, ă_grav,t, 0] cancels the in-plane
components of the estimated inhomogeneous gravity along the circular reference, so that
p̆ = ă and f̆ = ğ = 0 stay constant while h̆, k̆, L̆ follow (6.30) [FIX P9: the state is
[p, f, g, h, k, L]] under the normal component::

    d/dt [h, k, L] = [0, 0, sqrt(mu/ă^3)] + (a_n/2) sqrt(ă/mu) [s^2 cos L, s^2 sin L,
                                                                 2 (h sin L - k cos L)]

integrated by RK4 on the MPC's nodes from h̆, k̆, L̆ = the current estimate (notes [UNSPEC]
P26: reset at every orbit MPC step so that Δh = Δk = ΔL = 0 at t_k).

Attitude (6.32)-(6.34): σ̆_B/O = 0 and ω̆^B_B/I = ω^O_O/I(x̆_orb(t)) = [r a_n / h, 0, h / r^2]
(notes P27), with T̆_u = 0 (the thesis's "fictitious" reference; its drift is what the
attitude MPC corrects). The orbit reference is sampled at the attitude nodes by cubic Hermite
interpolation of the orbit guidance's node values (x̆, dx̆/dt), and dω̆/dt by a central
difference of that interpolant.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.control.ltv_mpc import ReferenceSamples
from proxops.scenarios.eros.gnc_models import Asteroid, AttitudeNodes, gravity_rtn

__all__ = [
    "AttitudeGuidance",
    "OrbitGuidance",
    "feedforward_fuel",
    "guidance_rates",
    "integrate_orbit_reference",
]


@nb.njit(cache=True)
def guidance_rates(t: float, x: np.ndarray, mu: float, radius: float, C: np.ndarray,
                   S: np.ndarray, n_max: int, omega: float, theta0: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(dx̆/dt of (6.30), ŭ of (6.29)) at the reference state x̆ = [ă, 0, 0, h, k, L]."""
    a = gravity_rtn(t, x, mu, radius, C, S, n_max, omega, theta0)
    p, h, k, L = x[0], x[3], x[4], x[5]
    s2 = 1.0 + h * h + k * k
    c = 0.5 * a[2] * np.sqrt(p / mu)
    dx = np.zeros(6)
    dx[3] = c * s2 * np.cos(L)
    dx[4] = c * s2 * np.sin(L)
    dx[5] = np.sqrt(mu / p**3) + c * 2.0 * (h * np.sin(L) - k * np.cos(L))
    u = np.zeros(3)
    u[0], u[1] = -a[0], -a[1]  # (6.29): the normal component is left uncancelled
    return dx, u


@nb.njit(cache=True)
def integrate_orbit_reference(t: np.ndarray, x0: np.ndarray, mu: float, radius: float,
                              C: np.ndarray, S: np.ndarray, n_max: int, omega: float,
                              theta0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RK4 of (6.30) through the times t (K,) from x0: x̆ (K, 6), dx̆/dt (K, 6), ŭ (K, 3)."""
    K = t.size
    X = np.empty((K, 6))
    Xd = np.empty((K, 6))
    U = np.empty((K, 3))
    x = x0.copy()
    for i in range(K):
        X[i] = x
        d, u = guidance_rates(t[i], x, mu, radius, C, S, n_max, omega, theta0)
        Xd[i] = d
        U[i] = u
        if i + 1 < K:
            h = t[i + 1] - t[i]
            k2, _ = guidance_rates(t[i] + 0.5 * h, x + 0.5 * h * d, mu, radius, C, S, n_max,
                                   omega, theta0)
            k3, _ = guidance_rates(t[i] + 0.5 * h, x + 0.5 * h * k2, mu, radius, C, S, n_max,
                                   omega, theta0)
            k4, _ = guidance_rates(t[i] + h, x + h * k3, mu, radius, C, S, n_max, omega,
                                   theta0)
            x = x + (h / 6.0) * (d + 2.0 * k2 + 2.0 * k3 + k4)
    return X, Xd, U


class OrbitGuidance:
    """Circular-orbit guidance (6.29)-(6.31) with the gravity model (C, S) to degree n_max.

    ``n_max < 2`` is the Keplerian (non-learning) guidance: ŭ = 0 and h, k constant."""

    def __init__(self, asteroid: Asteroid, a_ref: float, C: np.ndarray, S: np.ndarray,
                 n_max: int) -> None:
        self.asteroid = asteroid
        self.a_ref = float(a_ref)
        self.set_gravity(C, S, n_max)

    def set_gravity(self, C: np.ndarray, S: np.ndarray, n_max: int) -> None:
        """Replace the gravity estimate (learning: the orbit filter's current coefficients)."""
        self.C = np.ascontiguousarray(C, float)
        self.S = np.ascontiguousarray(S, float)
        self.n_max = int(n_max)

    def reference(self, t_nodes: np.ndarray, mee_hat: np.ndarray) -> ReferenceSamples:
        """x̆, dx̆/dt, ŭ at the nodes, from h̆, k̆, L̆ = the estimate ``mee_hat`` at t_nodes[0]."""
        x0 = np.array([self.a_ref, 0.0, 0.0, mee_hat[3], mee_hat[4], mee_hat[5]])
        a = self.asteroid
        X, Xd, U = integrate_orbit_reference(np.asarray(t_nodes, float), x0, a.mu, a.radius,
                                             self.C, self.S, self.n_max, a.omega, a.theta0)
        return ReferenceSamples(np.asarray(t_nodes, float), X, Xd, U)


def _hermite(ts: np.ndarray, xs: np.ndarray, ds: np.ndarray, t: np.ndarray) -> np.ndarray:
    i = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, ts.size - 2)
    h = ts[i + 1] - ts[i]
    s = ((t - ts[i]) / h)[:, None]
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return (h00 * xs[i] + h10 * h[:, None] * ds[i] + h01 * xs[i + 1]
            + h11 * h[:, None] * ds[i + 1])


@nb.njit(cache=True)
def _orbital_frames(t, X, mu, radius, C, S, n_max, omega, theta0):
    # r̆ (I), R_I^O and ω^O_O/I = [r a_n / h, 0, h / r^2] (notes P27) along the reference X
    K = t.size
    r = np.empty((K, 3))
    R = np.empty((K, 3, 3))
    w = np.empty((K, 3))
    for i in range(K):
        x = X[i].copy()
        ri, vi = rv_from_mee(x, mu)
        an = gravity_rtn(t[i], x, mu, radius, C, S, n_max, omega, theta0)[2]
        hv = np.cross(ri, vi)
        hn = np.sqrt(hv[0] ** 2 + hv[1] ** 2 + hv[2] ** 2)
        rn = np.sqrt(ri[0] ** 2 + ri[1] ** 2 + ri[2] ** 2)
        r[i] = ri
        R[i] = rtn_dcm(ri, vi)
        w[i, 0], w[i, 1], w[i, 2] = rn * an / hn, 0.0, hn / (rn * rn)
    return r, R, w


class AttitudeGuidance:
    """Attitude reference (6.32)-(6.34) along the latest orbit reference."""

    def __init__(self, asteroid: Asteroid, orbit: OrbitGuidance) -> None:
        self.asteroid = asteroid
        self.orbit = orbit
        self._orbit_ref: ReferenceSamples | None = None

    def set_orbit_reference(self, ref: ReferenceSamples) -> None:
        """The orbit guidance's latest samples (their span must cover the attitude horizon)."""
        self._orbit_ref = ref

    def _frame(self, t: np.ndarray):
        ref = self._orbit_ref
        a, o = self.asteroid, self.orbit
        return _orbital_frames(t, _hermite(ref.t, ref.x, ref.xdot, t), a.mu, a.radius, o.C,
                               o.S, o.n_max, a.omega, a.theta0)

    def reference(self, t_nodes: np.ndarray) -> tuple[ReferenceSamples, AttitudeNodes]:
        """x̆_att = [0, ω̆] and its rate at the nodes, and the orbit data the model needs."""
        if self._orbit_ref is None:
            raise RuntimeError("AttitudeGuidance needs set_orbit_reference() first")
        t = np.asarray(t_nodes, float)
        if t[0] < self._orbit_ref.t[0] - 1e-6 or t[-1] > self._orbit_ref.t[-1] + 1e-6:
            raise RuntimeError("attitude horizon outside the orbit reference's span")
        r, R, w = self._frame(t)
        dt = 1.0
        _, _, wp = self._frame(t + dt)
        _, _, wm = self._frame(t - dt)
        K = t.size
        x = np.concatenate([np.zeros((K, 3)), w], axis=1)
        xd = np.concatenate([np.zeros((K, 3)), (wp - wm) / (2 * dt)], axis=1)
        return ReferenceSamples(t, x, xd, np.zeros((K, 3))), AttitudeNodes(t, r, R, w)


def feedforward_fuel(asteroid: Asteroid, a_ref: float, inclination: float, C: np.ndarray,
                     S: np.ndarray, n_max: int, days: float = 14.0, step: float = 60.0,
                     mass: float = 1000.0, isp: float = 2900.0, g0: float = 9.8066
                     ) -> dict[str, float]:
    """Propellant [kg] of the guidance feed-forward alone along its own reference (notes 6.4).

    The reference starts at [ă, 0, 0, tan(i/2), 0, 0] and follows (6.30) for ``days``; the
    fuel is m0 / (g0 Isp) ∫ ||ŭ||_2 dt (the thesis's m_F with the 2-norm, notes P29).
    Also returns the mean |ŭ| and mean |a_n| [m/s^2]."""
    t = np.arange(0.0, days * 86400.0 + 0.5 * step, step)
    x0 = np.array([a_ref, 0.0, 0.0, np.tan(0.5 * inclination), 0.0, 0.0])
    a = asteroid
    X, _, U = integrate_orbit_reference(t, x0, a.mu, a.radius, np.ascontiguousarray(C),
                                        np.ascontiguousarray(S), n_max, a.omega, a.theta0)
    un = np.linalg.norm(U, axis=1)
    an = np.array([abs(gravity_rtn(t[i], X[i], a.mu, a.radius, C, S, n_max, a.omega,
                                   a.theta0)[2]) for i in range(0, t.size, 10)])
    integral = step * (un.sum() - 0.5 * (un[0] + un[-1]))  # trapezoid
    return {"fuel_kg": mass / (g0 * isp) * integral, "mean_u_rt": float(un.mean()),
            "mean_a_n": float(an.mean()), "final_h": float(X[-1, 3]),
            "final_k": float(X[-1, 4])}
