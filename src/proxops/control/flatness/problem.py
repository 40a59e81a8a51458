"""The 6-DOF rendezvous planning problem and its time-dependent data (thesis Sec. 3.1-3.3).

A :class:`RendezvousProblem` holds the vehicle (body-fixed thrusters, inertia, wheel array),
the target's Keplerian orbit, the boundary conditions and the discretization (N intervals,
``n_LOS`` LOS samples and ``n_rw`` wheel samples per interval, quintic clamped B-spline of the
MRP). :meth:`RendezvousProblem.window` builds, for the window ``[t_k, t_{k+N}]`` of MPC step k
(k = 0: the planning window), every matrix the LP, the NLP and the QP share:

* the LOS sample times ``t_{j,l}`` (thesis (3.18): in ``(t_{j-1}, t_j]``) and the wheel
  instants (all ``N n_rw + 1`` unique instants, notes ch. 3 Sec. 6.2 [AMBIG]);
* ``F`` (stacked ``Phi(t_{j,l}, t_k)``) and ``Gamma`` with ``x_S = F x_k + Gamma d``, ``d``
  the stacked LVLH impulses at the N+1 nodes (thesis (3.10), (3.24)). Sample s sees the
  impulse at node i when ``t_i <= t_s``: position is continuous across an impulse, so the LOS
  rows do not depend on it, and a sample at a node is the post-impulse state, which is what
  the terminal condition (after the braking impulse at ``t_N``) and the terminal costs use;
* the B-spline basis matrices ``K_sigma`` (nodes) and ``K_rw``, ``K_rw'``, ``K_rw''`` (wheel
  instants; the same for every window, which has the same shape shifted in time);
* ``omega_LI = [0, -nu_dot, 0]`` and its derivative ``[0, -nu_ddot, 0]`` at the wheel instants
  (L components, notes pitfall 14.6).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from proxops.astro.mrp import dcm_from_mrp
from proxops.astro.reaction_wheels import ReactionWheelArray
from proxops.astro.relative.orbit import LeaderOrbit
from proxops.astro.relative.yamanaka import relative_acceleration_matrix, ya_time_factors
from proxops.astro.thrusters import ThrusterArray
from proxops.numerics.bspline import ClampedBSpline
from proxops.sets.los_cone import LosCone, los_sample_times
from proxops.validation import InputError, require_finite, require_positive, require_shape

__all__ = ["RendezvousProblem", "Vehicle", "Window"]


@dataclass(frozen=True)
class Vehicle:
    """The chaser: thrusters, inertia ``J`` [kg m^2] (body) and the wheel array."""

    thrusters: ThrusterArray
    inertia: np.ndarray
    wheels: ReactionWheelArray

    def __post_init__(self) -> None:
        J = require_shape("vehicle.inertia", self.inertia, (3, 3)).astype(float)
        if not np.allclose(J, J.T, atol=1e-9 * np.abs(J).max()):
            raise InputError("vehicle.inertia", J, "must be symmetric")
        if np.linalg.eigvalsh(J).min() <= 0.0:
            raise InputError("vehicle.inertia", J, "must be positive definite")
        object.__setattr__(self, "inertia", J)


@dataclass(frozen=True)
class Window:
    """Time-dependent data of the window ``[t_k, t_{k+N}]`` (see the module docstring)."""

    k: int
    nodes: np.ndarray
    """Node (impulse) times [s], (N+1,)."""
    los_times: np.ndarray
    """LOS sample times [s], (N n_LOS,)."""
    rw_times: np.ndarray
    """Wheel constraint instants [s], (N n_rw + 1,)."""
    F: np.ndarray
    """(6 S, 6): stacked ``Phi(t_s, t_k)``."""
    Gamma: np.ndarray
    """(6 S, 3 (N+1)): stacked ``Phi(t_s, t_i) B`` where ``t_i <= t_s``."""
    omega_li: np.ndarray
    """(n_rw_instants, 3) ``[0, -nu_dot, 0]`` [rad/s], L components."""
    omega_li_dot: np.ndarray
    """(n_rw_instants, 3) ``[0, -nu_ddot, 0]`` [rad/s^2]."""
    nu_nodes: np.ndarray
    """True anomaly of the target at the nodes [rad]."""


@dataclass(frozen=True)
class RendezvousProblem:
    """Rendezvous planning problem (thesis (3.2)-(3.9)).

    Times are counted from ``t0 = 0`` [s]; states are thesis-LVLH ``[rho, rho_dot]``
    (m, m/s); attitudes are ``sigma_B/L`` MRPs. ``nu0`` is the target's true anomaly at t0.
    """

    vehicle: Vehicle
    orbit: LeaderOrbit
    nu0: float
    x0: np.ndarray
    xf: np.ndarray
    sigma0: np.ndarray
    sigmaf: np.ndarray
    los: LosCone
    duration: float = 900.0
    n_intervals: int = 20
    n_los: int = 2
    n_rw: int = 12
    degree: int = 5
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("x0", "xf"):
            object.__setattr__(self, name, require_shape(name, getattr(self, name), (6,)))
        for name in ("sigma0", "sigmaf"):
            s = require_shape(name, getattr(self, name), (3,)).astype(float)
            if s @ s > 1.0 + 1e-12:
                raise InputError(name, s, "must be a short-rotation MRP (|sigma| <= 1)")
            object.__setattr__(self, name, s)
        require_finite("nu0", self.nu0)
        require_positive("duration", self.duration)
        for name, lo in (("n_intervals", 2), ("n_los", 1), ("n_rw", 1), ("degree", 2)):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < lo:
                raise InputError(name, v, f"must be an integer >= {lo}")
        if self.los.violations(self.x0[None, :]).any():
            raise InputError("x0", self.x0, "must lie inside the LOS cone")
        if self.los.violations(self.xf[None, :], tol=1e-9).any():
            raise InputError("xf", self.xf, "must lie inside the LOS cone")
        if np.any(self.xf[3:] != 0.0):
            raise InputError("xf", self.xf, "must be at rest (thesis (3.9): rho_dot(tf) = 0)")

    # --- constants -------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """Interval between impulses ``(tf - t0)/N`` [s] (the MPC sampling period)."""
        return float(self.duration) / int(self.n_intervals)

    @property
    def N(self) -> int:
        return int(self.n_intervals)

    @property
    def n_coeffs(self) -> int:
        """Control points ``n_c = N + degree`` (= N + 5, notes ch. 3 Sec. 6.1)."""
        return self.N + int(self.degree)

    def nu_at(self, t: ArrayLike) -> np.ndarray:
        """Unwrapped true anomaly of the target at times ``t`` [s] (Kepler's equation)."""
        tt = np.asarray(t, float)
        M0 = float(self.orbit.mean_anomaly(self.nu0))
        return np.asarray(self.orbit.true_anomaly(M0 + self.orbit.mean_motion * tt), float)

    def omega_li(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``omega_LI = [0, -nu_dot, 0]`` and ``[0, -nu_ddot, 0]`` (L) at times ``t``, (n, 3)."""
        nu = np.atleast_1d(self.nu_at(t))
        e, k2 = self.orbit.e, self.orbit.k2
        rho = 1.0 + e * np.cos(nu)
        nu_dot = k2 * rho**2
        nu_ddot = -2.0 * k2**2 * e * np.sin(nu) * rho**3
        w = np.zeros((nu.size, 3))
        wd = np.zeros((nu.size, 3))
        w[:, 1], wd[:, 1] = -nu_dot, -nu_ddot
        return w, wd

    @cached_property
    def h_tot(self) -> np.ndarray:
        """Constant body-frame total momentum ``J R(sigma0) omega_LI(t0)`` [N m s] (wheels at
        rest and ``omega_B/L(t0) = 0``, notes ch. 3 Sec. 1.2)."""
        w, _ = self.omega_li(0.0)
        return self.vehicle.inertia @ (dcm_from_mrp(self.sigma0) @ w[0])

    @cached_property
    def spline(self) -> ClampedBSpline:
        """Clamped spline space on the window nodes relative to the window start."""
        return ClampedBSpline(np.arange(self.N + 1) * self.dt, self.degree)

    @cached_property
    def basis(self) -> dict[str, np.ndarray]:
        """Basis matrices (relative time, the same for every window): ``node`` (N+1, n_c),
        ``node_d`` (first derivative at the nodes), ``rw0``/``rw1``/``rw2`` (wheel instants,
        derivatives 0-2), ``refit`` (the square (3.39) system)."""
        sp = self.spline
        nodes = np.arange(self.N + 1) * self.dt
        rw = np.arange(self.N * self.n_rw + 1) * (self.dt / self.n_rw)
        ends = np.array([0.0, nodes[-1]])
        refit = np.vstack([sp.basis(nodes, 0), sp.basis(ends, 1), sp.basis(ends, 2)])
        return {"node": sp.basis(nodes, 0), "node_d": sp.basis(nodes, 1),
                "node_dd": sp.basis(nodes, 2),
                "rw0": sp.basis(rw, 0), "rw1": sp.basis(rw, 1), "rw2": sp.basis(rw, 2),
                "refit": refit}

    # --- windows ---------------------------------------------------------------------------
    def window(self, k: int = 0) -> Window:
        """Matrices of the window starting at node ``k`` (cached)."""
        if k in self._cache:
            return self._cache[k]
        N, dt = self.N, self.dt
        t_start = k * dt
        nodes = t_start + np.arange(N + 1) * dt
        los_t = los_sample_times(t_start, dt, N, self.n_los)
        rw_t = t_start + np.arange(N * self.n_rw + 1) * (dt / self.n_rw)
        times = np.concatenate([los_t, nodes])
        nu = self.nu_at(times)
        # drift integral J = k^2 (t - t_ref) with t_ref = t0 (any reference, notes Sec. 3)
        M, Nf = ya_time_factors(nu, self.orbit.k2 * times, self.orbit)
        S = los_t.size
        Ms, Nn = M[:S], Nf[S:]
        F = np.einsum("sab,bc->sac", Ms, Nn[0]).reshape(6 * S, 6)
        G = np.einsum("sab,ibc->siac", Ms, Nn[:, :, 3:6])  # (S, N+1, 6, 3)
        see = nodes[None, :] <= los_t[:, None] + 1e-9 * dt
        G = G * see[:, :, None, None]
        Gamma = G.transpose(0, 2, 1, 3).reshape(6 * S, 3 * (N + 1))
        w, wd = self.omega_li(rw_t)
        win = Window(k, nodes, los_t, rw_t, F, Gamma, w, wd, nu[S:])
        self._cache[k] = win
        return win

    def intersample_maps(self, k: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Curvature maps of the arcs between the LOS samples of window k (cached).

        The plan's relative motion between two consecutive cone instants ``t_s - h`` and
        ``t_s`` (``h = dt / n_LOS``; the first one of a window is ``t_k``) is one ballistic
        arc (the impulses sit on the nodes, which are cone instants). For a cone row
        ``m(t) = b - a' rho(t)`` with ``m >= 0`` at both ends, ``e = m - chord`` vanishes at
        both ends and ``e'' = m'' = -a' rho''``, so on the arc (the interpolation-error bound
        of a C^2 function; equality for a constant ``rho''``, at the midpoint)

            m(t) >= chord(t) - (h^2 / 8) max(0, max_tau (-a' rho''(tau)))          (*)

        A sample whose row is tightened by the (h^2/8) term of both arcs it ends or starts
        therefore keeps the whole arc inside. ``rho''`` is the linearized Keplerian relative
        acceleration (:func:`relative_acceleration_matrix`) of the arc's state, evaluated at
        the two ends of each arc (the start after, the end before a node's impulse): along a
        22.5 s arc ``a' rho''`` is affine in time to ``O(omega^2 h^2)`` (~1e-6 of itself), so
        its extreme on the arc is at an end.

        Returns ``(Fq, Gq)`` of shapes ``(S, 4, 3, 6)`` and ``(S, 4, 3, 3(N+1))``:
        ``-(h^2/8) rho''(tau)`` at the four ends ``tau`` of the two arcs adjacent to sample s
        (ending at it, then starting at it; the last sample of the window repeats its left
        arc) is ``Fq[s, e] x_k + Gq[s, e] d`` (``d`` the stacked LVLH impulses), so that row
        ``a``'s margin (*) at that end is ``a' (Fq[s, e] x_k + Gq[s, e] d)``."""
        key = ("intersample", k)
        if key in self._cache:
            return self._cache[key]
        N, dt, n1 = self.N, self.dt, int(self.n_los)
        S, h = N * n1, dt / n1
        t_start = k * dt
        nodes = t_start + np.arange(N + 1) * dt
        i = np.arange(S)
        taus = t_start + np.stack([i * h, (i + 1) * h], axis=1).ravel()  # (2S,) arc ends
        times = np.concatenate([taus, nodes])
        nu = self.nu_at(times)
        M, Nf = ya_time_factors(nu, self.orbit.k2 * times, self.orbit)
        acc = relative_acceleration_matrix(nu[:2 * S], self.orbit)  # (2S, 3, 6)
        AM = np.einsum("tab,tbc->tac", acc, M[:2 * S]) * (-h * h / 8.0)  # (2S, 3, 6)
        Fa = np.einsum("tab,bc->tac", AM, Nf[2 * S]).reshape(S, 2, 3, 6)
        Ga = np.einsum("tab,ibc->tiac", AM, Nf[2 * S:, :, 3:6])  # (2S, N+1, 3, 3)
        # an arc of interval j (0-based) follows node j's impulse and precedes node j+1's
        see = np.arange(N + 1)[None, :] <= (i // n1)[:, None]
        Ga = (Ga.reshape(S, 2, N + 1, 3, 3) * see[:, None, :, None, None]).transpose(
            0, 1, 3, 2, 4).reshape(S, 2, 3, 3 * (N + 1))
        right = np.minimum(i + 1, S - 1)
        out = (np.concatenate([Fa, Fa[right]], axis=1),
               np.concatenate([Ga, Ga[right]], axis=1))
        self._cache[key] = out
        return out

    def fit_control_points(self, node_sigmas: ArrayLike, start_rates: ArrayLike | None = None,
                           rest_node: int | None = None) -> np.ndarray:
        """Control points (n_c, 3) through the node attitudes (N+1, 3) with zero first and
        second derivatives at both ends (thesis (3.39), corrected rows), or with the given
        ``start_rates = (sigma_dot, sigma_ddot)`` at the window start.

        ``rest_node = j`` (``0 < j < N``): the spline is also at rest, ``sigma_dot(t_j) = 0``,
        on the interior node j, in place of the interpolation row of node j + 1 (the square
        system keeps both end conditions; not in the thesis). For the window's node at t_N
        this keeps the NLP's clamped end (3.9) in the shifted reference, which (3.39) alone
        gives a slope (``[mpc] refit_end_slope``)."""
        S = require_shape("node_sigmas", node_sigmas, (self.N + 1, 3))
        rhs = np.zeros((self.n_coeffs, 3))
        rhs[: self.N + 1] = S
        if start_rates is not None:
            sd, sdd = start_rates
            rhs[self.N + 1] = sd
            rhs[self.N + 3] = sdd
        A = self.basis["refit"]
        if rest_node is not None:
            j = rest_node
            if isinstance(j, bool) or not isinstance(j, int | np.integer) or not 0 < j < self.N:
                raise InputError("rest_node", j, f"must be an interior node in [1, {self.N - 1}]")
            A = A.copy()
            A[j + 1] = self.basis["node_d"][j]  # sigma_dot(t_j) = 0 replaces sigma(t_{j+1})
            rhs[j + 1] = 0.0
        return np.linalg.solve(A, rhs)

    # --- derived quantities of a plan ---------------------------------------------------------
    def lvlh_impulses(self, dv: ArrayLike, node_sigmas: ArrayLike) -> np.ndarray:
        """(N+1, 3) LVLH impulses ``sum_p R(sigma_i)^T w_p dV_p,i`` (thesis (3.1)) of thruster
        impulses ``dv`` (n_T, N+1) at node attitudes (N+1, 3)."""
        W = self.vehicle.thrusters.directions
        out = np.empty((self.N + 1, 3))
        for i in range(self.N + 1):
            out[i] = (W @ dcm_from_mrp(np.asarray(node_sigmas[i], float))).T @ dv[:, i]
        return out

    def states(self, d: ArrayLike, k: int = 0, xk: ArrayLike | None = None) -> np.ndarray:
        """(S, 6) LOS-sample states of the window for the stacked LVLH impulses ``d``."""
        win = self.window(k)
        x = self.x0 if xk is None else np.asarray(xk, float)
        return (win.F @ x + win.Gamma @ np.asarray(d, float).ravel()).reshape(-1, 6)
