"""Generic linear time-varying (LTV) reference-tracking MPC (thesis eqs. (6.35)-(6.52)).

One controller for any dynamics ``x' = f(t, x, u)`` and any reference (x̆(t), ŭ(t)):

1. **Linearization** about the reference (6.37)-(6.40): ``A(t) = df/dx`` and ``B(t) = df/du``
   at (x̆(t), ŭ(t)) by complex-step differentiation (exact to round-off, Squire & Trapp 1998)
   of a vectorized, complex-safe callable, by central differences for a real-only callable, or
   from a user Jacobian. ``A`` includes d(B ŭ)/dx, since it is the derivative of the full
   ``f`` at ŭ. The drift (6.40) is ``Δẋ̆ = f(x̆, ŭ) - dx̆/dt``.
2. **Transition, input matrix and drift per interval** (6.41)-(6.45): on every interval
   [t_{j-1}, t_j) the augmented linear ODE Z' = A Z + [0 | B | Δẋ̆], Z(t_{j-1}) = [I | 0 | 0]
   gives Z(t_j) = [Φ_j | Γ_j | d_j], with Φ_j = Φ(t_j, t_{j-1}),
   Γ_j = ∫ Φ(t_j, τ) B(τ) dτ (PAM input, (6.44)) and d_j = ∫ Φ(t_j, τ) Δẋ̆(τ) dτ (the accumulated
   drift of (6.42), read as the forced response; notes ch. 6 Sec. 3.3 [AMBIG]). It is
   integrated by classical RK4 with ``substeps`` steps per interval, all N intervals at once
   (batched matrix products): A, B and the drift are needed only at the RK4 nodes, which are
   evaluated in ONE vectorized call of the dynamics.
3. **Condensing** (6.48)-(6.50): Δx_S = F Δx_k + G Δu_S + Δx̆_S with the block lower-triangular
   G[j, i] = Φ(t_{k+j}, t_{k+i}) Γ_{k+i} (the last diagonal block uses Φ(t_{k+N}, ·), notes
   P11), built by the recursion G[j] = Φ_j G[j-1] plus Γ_j on the diagonal.
4. **QP** (6.46)-(6.51): min Σ_j (Δx_jᵀ Q Δx_j + Δu_jᵀ R Δu_j), with the thesis's
   Q = γ Q_x, R = I (Q_x's P10 fix: Δx_j), subject to u_min <= ŭ_j + Δu_j <= u_max. Inputs
   listed as fixed have Δu ≡ 0 (the orbit QP's nullified out-of-plane increment (6.53): the
   equality A_Su_n Δu_S = 0 is applied by dropping those variables). The QP is box
   constrained only, so it is always feasible; a numerical failure is returned with
   ``ok=False`` and the feed-forward ŭ_1 (clipped to the bounds) as the command -- never an
   exception.

The Hessian H = 2 (G̃ᵀ G̃ + R_S) (G̃ = the Q-weighted rows of G) changes every step (LTV), so
the solvers get it per step through their update interfaces: DAQP (``daqp.Model.update``,
the working set of the last solve warm-starts the next) or OSQP (``update(Px=...)``, a fixed
dense upper-triangular pattern, warm-started primal/dual). Everything that does not depend on
the step (weights, index maps, work arrays, the solver workspace) is built once.

Units: Q, R, the bounds and the dynamics share the caller's units; a scenario that wants the
thesis's γ to mean something chooses its units (the Eros instance uses canonical units,
notes P21).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from proxops.control.qp_backends import BackendResult
from proxops.validation import InputError, require_choice, require_finite, require_positive

__all__ = [
    "HorizonModel",
    "LtvMpc",
    "MpcStep",
    "Prediction",
    "ReferenceSamples",
    "jacobians",
]

Dynamics = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
"""``f(t, x, u) -> xdot`` vectorized over a batch: t (K,), x (K, n), u (K, m) -> (K, n)."""

_JACOBIANS = ("complex", "central")
SOLVERS = ("daqp", "osqp")


@dataclass(frozen=True)
class ReferenceSamples:
    """The reference at the RK4 nodes of :meth:`LtvMpc.nodes` (K = N * 2 * substeps + 1).

    Attributes
    ----------
    t : (K,) node times [s]
    x : (K, n) reference state x̆
    xdot : (K, n) its time derivative dx̆/dt (from the guidance law that generated it)
    u : (K, m) feed-forward input ŭ
    """

    t: np.ndarray
    x: np.ndarray
    xdot: np.ndarray
    u: np.ndarray


@dataclass(frozen=True)
class Prediction:
    """Discretized LTV model over one horizon (6.43)-(6.50).

    ``phi[j] = Φ(t_{j+1}, t_j)``, ``gamma[j] = Γ_{j+1}``, ``drift[j] = d_{j+1}`` per interval;
    the condensed ``F`` (nN x n), ``G`` (nN x mN, all inputs), ``D`` (nN, accumulated drift
    Δx̆_S) and the interval-averaged feed-forward ``u_ff`` (N, m), (6.45).
    """

    phi: np.ndarray
    gamma: np.ndarray
    drift: np.ndarray
    F: np.ndarray
    G: np.ndarray
    D: np.ndarray
    u_ff: np.ndarray


@dataclass(frozen=True)
class HorizonModel:
    """Φ, Γ and the drift (6.41)-(6.45) of q >= N consecutive intervals (:meth:`LtvMpc.discretize`).

    A reference that does not change between steps (its samples at a given time are the same
    in every step's horizon) gives every interval the same Φ_j, Γ_j, d_j in each horizon that
    contains it, so the steps k, k+1, ..., k+q-N can share one linearization and one
    integration over the union of their horizons (:meth:`LtvMpc.step_in`).

    Attributes
    ----------
    ref : the reference at ``LtvMpc.nodes(t0, q)``
    phi, gamma, drift : (q, n, n), (q, n, m), (q, n) per interval
    """

    ref: ReferenceSamples
    phi: np.ndarray
    gamma: np.ndarray
    drift: np.ndarray

    @property
    def intervals(self) -> int:
        """q, the number of intervals covered."""
        return int(self.phi.shape[0])


@dataclass(frozen=True)
class MpcStep:
    """Result of one MPC step.

    ``u`` (m,) is the command for [t_k, t_k + dt): ŭ_1 + Δu*_1, or the clipped feed-forward if
    the QP failed (``ok`` False, ``status`` says why). ``du`` (N, m) is the optimal increment
    sequence (zeros on failure), ``dx_pred`` (N, n) the predicted tracking errors Δx_S.
    ``timings`` holds seconds per phase: linearize, integrate, condense, qp, total.
    """

    u: np.ndarray
    du: np.ndarray
    u_ff: np.ndarray
    dx_pred: np.ndarray
    ok: bool
    status: str
    iterations: int
    cost: float
    timings: dict[str, float] = field(default_factory=dict)


def jacobians(dynamics: Dynamics, t: np.ndarray, x: np.ndarray, u: np.ndarray,
              method: str = "complex", rel_step: float | None = None,
              input_matrix: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A = df/dx, B = df/du and f at K points in one vectorized call of ``dynamics``.

    Parameters
    ----------
    dynamics : ``f(t, x, u)``, vectorized over the first axis (complex-safe for "complex")
    t, x, u : (K,), (K, n), (K, m)
    method : "complex" (complex step, h = 1e-30 * max(1, |z_i|)) or "central" (central
        differences, h = rel_step * max(1, |z_i|), rel_step default 1e-6)
    input_matrix : optional ``B(t, x) -> (K, n, m)`` of a control-affine system
        ``f = f0(t, x) + B(t, x) u``; then only the n state directions are perturbed (A still
        includes d(B u)/dx, since f is evaluated at u)

    Returns
    -------
    A (K, n, n), B (K, n, m), f (K, n)
    """
    method = require_choice("jacobian", method, _JACOBIANS)
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    u = np.asarray(u, float)
    K, n = x.shape
    m = u.shape[1]
    if input_matrix is not None:
        def fx(tt, xx, uu_unused):
            return dynamics(tt, xx, np.broadcast_to(u, (xx.shape[0] // K, K, m))
                            .reshape(-1, m).astype(xx.dtype))
        A, _, f0 = jacobians(fx, t, x, np.zeros((K, 0)), method, rel_step)
        return A, np.asarray(input_matrix(t, x)), f0
    nd = n + m
    z = np.concatenate([x, u], axis=1)  # (K, nd)
    if method == "complex":
        h = 1e-30 * np.maximum(1.0, np.abs(z))  # (K, nd)
        zc = np.broadcast_to(z, (nd, K, nd)).astype(complex)
        idx = np.arange(nd)
        zc[idx, :, idx] += 1j * h.T
        tt = np.broadcast_to(t, (nd, K)).reshape(-1)
        fz = np.asarray(dynamics(tt, zc[..., :n].reshape(nd * K, n),
                                    zc[..., n:].reshape(nd * K, m)))
        fz = fz.reshape(nd, K, n)
        J = (fz.imag / h.T[:, :, None]).transpose(1, 2, 0)  # (K, n, nd)
        f0 = fz[0].real
    else:
        step = 1e-6 if rel_step is None else rel_step
        h = step * np.maximum(1.0, np.abs(z))
        zp = np.broadcast_to(z, (2, nd, K, nd)).copy()
        idx = np.arange(nd)
        zp[0, idx, :, idx] += h.T
        zp[1, idx, :, idx] -= h.T
        tt = np.broadcast_to(t, (2, nd, K)).reshape(-1)
        fz = np.asarray(dynamics(tt, zp[..., :n].reshape(2 * nd * K, n),
                                    zp[..., n:].reshape(2 * nd * K, m)))
        fz = fz.reshape(2, nd, K, n)
        J = ((fz[0] - fz[1]) / (2.0 * h.T[:, :, None])).transpose(1, 2, 0)
        f0 = np.asarray(dynamics(t, x, u))
    return J[:, :, :n], J[:, :, n:], f0


class _DaqpLtv:
    """DAQP box QP whose Hessian changes every step (``Model.update(H=...)``, warm working set)."""

    name = "daqp"

    def __init__(self, nz: int, primal_tol: float = 1e-9, iter_limit: int = 2000) -> None:
        import daqp

        self._daqp = daqp
        self._nz = nz
        self._settings = {"primal_tol": primal_tol, "iter_limit": iter_limit}
        self._A = np.zeros((0, nz))
        self._model = None

    def solve(self, H, f, lb, ub) -> BackendResult:
        t0 = time.perf_counter()
        H = np.ascontiguousarray(H)
        bu = np.ascontiguousarray(ub, dtype=float)
        bl = np.ascontiguousarray(lb, dtype=float)
        if self._model is None:
            self._model = self._daqp.Model()
            self._model.settings = self._settings
            flag, _ = self._model.setup(H, f, self._A, bu, bl)
            if flag < 0:
                self._model = None
                return BackendResult(None, False, f"setup flag {flag}", 0,
                                     time.perf_counter() - t0)
        else:
            self._model.update(H=H, f=f, bupper=bu, blower=bl)
        z, _, flag, info = self._model.solve()
        dt = time.perf_counter() - t0
        ok = flag > 0
        if not ok:
            self._model = None  # next solve starts from a clean workspace
        return BackendResult(np.array(z) if ok else None, ok, f"daqp flag {flag}",
                             int(info.get("iterations", -1)), dt)


class _OsqpLtv:
    """OSQP box QP with a fixed dense upper-triangular P pattern updated by ``Px``."""

    name = "osqp"

    def __init__(self, nz: int, eps: float = 1e-9, max_iter: int = 20000) -> None:
        import osqp
        from scipy import sparse

        self._osqp, self._sparse = osqp, sparse
        self._nz = nz
        rows, cols = np.triu_indices(nz)
        order = np.lexsort((rows, cols))  # CSC order: by column, then row
        self._r, self._c = rows[order], cols[order]
        self._opts = {"eps_abs": eps, "eps_rel": eps, "max_iter": max_iter,
                      "polishing": False, "verbose": False}
        self._solver = None

    def solve(self, H, f, lb, ub) -> BackendResult:
        t0 = time.perf_counter()
        px = np.ascontiguousarray(H[self._r, self._c])
        if self._solver is None:
            sp = self._sparse
            P = sp.csc_matrix((px, (self._r, self._c)), shape=(self._nz, self._nz))
            self._solver = self._osqp.OSQP()
            self._solver.setup(P, f, sp.identity(self._nz, format="csc"), lb, ub, **self._opts)
        else:
            self._solver.update(Px=px, q=f, l=lb, u=ub)
        res = self._solver.solve(raise_error=False)
        dt = time.perf_counter() - t0
        ok = res.info.status_val in (1, 2)
        return BackendResult(np.array(res.x) if ok else None, ok, str(res.info.status),
                             int(res.info.iter), dt)


class LtvMpc:
    """LTV reference-tracking MPC (6.35)-(6.52) for a vectorized dynamics callable.

    Parameters
    ----------
    dynamics : ``f(t, x, u) -> xdot``, vectorized over a batch (see :data:`Dynamics`);
        complex-safe for ``jacobian="complex"``
    n_x, n_u : state and input dimensions
    horizon : N, number of PAM intervals
    dt : interval length Δt [s]
    Q : (n, n) state weight (the thesis: γ Q_x), symmetric positive semidefinite
    R : (m, m) input weight (default identity, the thesis)
    u_min, u_max : (m,) input bounds (applied to ŭ_j + Δu_j, (6.47))
    fixed_inputs : indices of inputs whose increment is nullified (Δu ≡ 0), e.g. (2,) for
        the orbit QP's out-of-plane component (6.53)
    substeps : RK4 steps per interval for Φ, Γ and the drift
    jacobian : "complex" | "central" | a callable ``jac(t, x, u) -> (A, B, f)`` batched
    solver : "daqp" | "osqp"
    state_error : optional ``e(x, x_ref) -> Δx`` (e.g. to wrap an angle); default x - x_ref
    input_matrix : optional ``B(t, x) -> (K, n, m)`` for a control-affine model (saves the
        m input directions of the numerical Jacobian)
    input_scale : (m,) positive scale of the QP's variables, z = Δu / input_scale (only the
        conditioning of the QP changes, not its solution: R and the bounds are in input units)
    """

    def __init__(self, dynamics: Dynamics, n_x: int, n_u: int, horizon: int, dt: float,
                 Q: np.ndarray, R: np.ndarray | None = None, *, u_min: np.ndarray,
                 u_max: np.ndarray, fixed_inputs: tuple[int, ...] = (), substeps: int = 4,
                 jacobian: str | Callable = "complex", solver: str = "daqp",
                 state_error: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                 input_scale: np.ndarray | None = None,
                 input_matrix: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
                 ) -> None:
        n, m = int(n_x), int(n_u)
        if n < 1 or m < 1:
            raise InputError("n_x, n_u", (n_x, n_u), "must be positive integers")
        N = int(horizon)
        if N < 1:
            raise InputError("horizon", horizon, "must be a positive integer")
        self.dt = require_positive("dt", dt)
        if int(substeps) < 1:
            raise InputError("substeps", substeps, "must be a positive integer")
        Q = require_finite("Q", Q)
        if Q.shape != (n, n) or not np.allclose(Q, Q.T):
            raise InputError("Q", Q.shape, f"must be a symmetric {n}x{n} matrix")
        R = np.eye(m) if R is None else require_finite("R", R)
        if R.shape != (m, m) or not np.allclose(R, R.T):
            raise InputError("R", R.shape, f"must be a symmetric {m}x{m} matrix")
        self.u_min = require_finite("u_min", np.broadcast_to(u_min, (m,))).astype(float)
        self.u_max = require_finite("u_max", np.broadcast_to(u_max, (m,))).astype(float)
        if np.any(self.u_min >= self.u_max):
            raise InputError("u_min, u_max", (self.u_min, self.u_max), "need u_min < u_max")
        fixed = tuple(sorted({int(i) for i in fixed_inputs}))
        if any(i < 0 or i >= m for i in fixed) or len(fixed) == m:
            raise InputError("fixed_inputs", fixed_inputs,
                             f"must be distinct indices in 0..{m - 1}, leaving one free")
        if not callable(jacobian):
            require_choice("jacobian", jacobian, _JACOBIANS)
        require_choice("solver", solver, SOLVERS)
        self.dynamics = dynamics
        self.n, self.m, self.N, self.M = n, m, N, int(substeps)
        self.jacobian = jacobian
        self.input_matrix = input_matrix
        self.state_error = state_error
        self.Q, self.R = Q, R
        w, V = np.linalg.eigh(Q)
        if np.any(w < -1e-12 * max(1.0, np.abs(w).max())):
            raise InputError("Q", w, "must be positive semidefinite")
        keep = w > 1e-14 * max(1.0, np.abs(w).max())
        self._L = (np.sqrt(w[keep])[:, None] * V[:, keep].T)  # Q = Lᵀ L, only weighted rows
        self.free = np.array([i for i in range(m) if i not in fixed], dtype=int)
        self.fixed = np.array(fixed, dtype=int)
        mf = self.free.size
        self._cols = (np.arange(N)[:, None] * m + self.free[None, :]).reshape(-1)
        scale = np.ones(m) if input_scale is None else require_finite(
            "input_scale", np.broadcast_to(input_scale, (m,))).astype(float)
        if np.any(scale <= 0):
            raise InputError("input_scale", scale, "must be positive")
        self._zs = np.tile(scale[self.free], N)  # Δu = z * _zs
        Rf = R[np.ix_(self.free, self.free)] * np.outer(scale[self.free], scale[self.free])
        self._R2 = 2.0 * np.kron(np.eye(N), Rf)
        self._qp = (_DaqpLtv if solver == "daqp" else _OsqpLtv)(N * mf)
        self.solver = solver
        # node offsets within one interval: 0, h/2, h, ..., Δt (2M+1 per interval, shared ends)
        self._tau = np.arange(N * 2 * self.M + 1) * (self.dt / (2 * self.M))

    # ------------------------------------------------------------------ model
    def nodes(self, t0: float, intervals: int | None = None) -> np.ndarray:
        """Times [s] at which :meth:`step` needs the reference (K = 2 N substeps + 1), or,
        with ``intervals`` = q, those of q consecutive intervals from t0 (the span of the
        steps :meth:`discretize` serves: q = N + s - 1 for s steps)."""
        if intervals is None:
            return float(t0) + self._tau
        q = int(intervals)
        if isinstance(intervals, bool) or q != intervals or q < self.N:
            raise InputError("intervals", intervals, f"must be an integer >= N = {self.N}")
        # the same expression as _tau, so the first K nodes equal nodes(t0) bit for bit
        return float(t0) + np.arange(q * 2 * self.M + 1) * (self.dt / (2 * self.M))

    def _linearize(self, ref: ReferenceSamples):
        if callable(self.jacobian):
            A, B, f = self.jacobian(ref.t, ref.x, ref.u)
        else:
            A, B, f = jacobians(self.dynamics, ref.t, ref.x, ref.u, self.jacobian,
                                input_matrix=self.input_matrix)
        return np.asarray(A), np.asarray(B), np.asarray(f) - ref.xdot

    def _integrate(self, A, B, c):
        # RK4 on Z' = A Z + E, E = [0 | B | c], all N intervals at once (6.41)-(6.45)
        n, m, M = self.n, self.m, self.M
        N = (A.shape[0] - 1) // (2 * M)  # intervals sampled (N, or q of a HorizonModel)
        h = self.dt / M
        E = np.concatenate([np.zeros((A.shape[0], n, n)), B, c[:, :, None]], axis=2)
        Z = np.zeros((N, n, n + m + 1))
        Z[:, :, :n] = np.eye(n)
        base = np.arange(N) * 2 * M
        for q in range(M):
            i0, ih, i1 = base + 2 * q, base + 2 * q + 1, base + 2 * q + 2
            k1 = A[i0] @ Z + E[i0]
            k2 = A[ih] @ (Z + 0.5 * h * k1) + E[ih]
            k3 = A[ih] @ (Z + 0.5 * h * k2) + E[ih]
            k4 = A[i1] @ (Z + h * k3) + E[i1]
            Z += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return Z[:, :, :n], Z[:, :, n:n + m], Z[:, :, n + m]

    def _condense(self, phi, gamma, drift):
        # (6.48)-(6.50): F_j = Φ_j F_{j-1}; G row j = Φ_j G row j-1, Γ_j on the diagonal
        n, m, N = self.n, self.m, self.N
        F = np.empty((N * n, n))
        G = np.zeros((N * n, N * m))
        D = np.empty(N * n)
        Fj = np.eye(n)
        Dj = np.zeros(n)
        for j in range(N):
            r = slice(j * n, (j + 1) * n)
            Fj = phi[j] @ Fj
            Dj = phi[j] @ Dj + drift[j]
            F[r], D[r] = Fj, Dj
            if j:
                G[r, :j * m] = phi[j] @ G[(j - 1) * n:j * n, :j * m]
            G[r, j * m:(j + 1) * m] = gamma[j]
        return F, G, D

    def _feedforward(self, u_nodes):
        # (6.45): ŭ_j = (1/Δt) ∫ ŭ dt over each interval, composite Simpson on the RK4 nodes
        N, M, m = self.N, self.M, self.m
        seg = u_nodes[:-1].reshape(N, 2 * M, m)
        ends = u_nodes[2 * M::2 * M]
        w = np.tile([2.0, 4.0], M)
        w[0] = 1.0
        tot = np.einsum("k,jkm->jm", w, seg) + ends
        return tot / (6.0 * M)

    def predict(self, ref: ReferenceSamples) -> Prediction:
        """The discretized model (6.43)-(6.50) over the horizon sampled by ``ref``."""
        self._check_ref(ref)
        A, B, c = self._linearize(ref)
        phi, gamma, drift = self._integrate(A, B, c)
        F, G, D = self._condense(phi, gamma, drift)
        return Prediction(phi, gamma, drift, F, G, D, self._feedforward(ref.u))

    def _check_ref(self, ref: ReferenceSamples, intervals: int | None = None) -> None:
        tau = self._tau if intervals is None else self.nodes(0.0, intervals)
        K = tau.size
        for name, arr, w in (("x", ref.x, self.n), ("xdot", ref.xdot, self.n),
                             ("u", ref.u, self.m)):
            if np.shape(arr) != (K, w):
                raise InputError(f"reference.{name}", np.shape(arr), f"must be ({K}, {w})")
        if np.shape(ref.t) != (K,) or not np.allclose(ref.t - ref.t[0], tau, rtol=0,
                                                      atol=1e-9 * self.dt * self.N):
            what = "LtvMpc.nodes(t_k)" if intervals is None else "LtvMpc.nodes(t_k, q)"
            raise InputError("reference.t", np.shape(ref.t), f"must be {what}")

    def discretize(self, ref: ReferenceSamples) -> HorizonModel:
        """Linearize and integrate (6.37)-(6.45) once over every interval sampled by ``ref``
        (taken at ``nodes(t0, q)``, q >= N); :meth:`step_in` then solves the steps whose
        horizons lie inside, each with exactly the Φ, Γ and drift :meth:`step` would compute
        from the same samples (each node and each interval is processed independently of the
        others, so the result does not depend on q)."""
        K = np.shape(ref.t)[0] if np.ndim(ref.t) == 1 else -1
        q = (K - 1) // (2 * self.M)
        if K < 1 or q * 2 * self.M + 1 != K or q < self.N:
            raise InputError("reference.t", np.shape(ref.t),
                             f"must be LtvMpc.nodes(t_k, q) with q >= N = {self.N}")
        self._check_ref(ref, q)
        A, B, c = self._linearize(ref)
        phi, gamma, drift = self._integrate(A, B, c)
        return HorizonModel(ref, phi, gamma, drift)

    def step_in(self, x0: np.ndarray, model: HorizonModel, first: int) -> MpcStep:
        """:meth:`step` at t_k = node ``2 M first`` of ``model`` (the step whose horizon is
        intervals first .. first + N - 1 of it), on the stored discretization; never raises on
        a QP failure. ``timings`` has no linearize / integrate time (done by
        :meth:`discretize`)."""
        j = int(first)
        if isinstance(first, bool) or j != first or j < 0 or j + self.N > model.intervals:
            raise InputError("first", first, f"must be an integer in 0..{model.intervals - self.N}")
        t_start = time.perf_counter()
        a, b = 2 * self.M * j, 2 * self.M * (j + self.N) + 1
        sl = slice(j, j + self.N)
        return self._solve(x0, model.ref.x[a], model.ref.u[a:b], model.phi[sl],
                           model.gamma[sl], model.drift[sl], t_start, t_start, t_start)

    # ------------------------------------------------------------------- step
    def step(self, x0: np.ndarray, ref: ReferenceSamples) -> MpcStep:
        """Solve the QP (6.51) at t_k = ref.t[0] from the state x0; never raises on a QP failure.

        Returns the command for the first interval and the diagnostics (:class:`MpcStep`).
        """
        t_start = time.perf_counter()
        self._check_ref(ref)
        A, B, c = self._linearize(ref)
        t_lin = time.perf_counter()
        phi, gamma, drift = self._integrate(A, B, c)
        t_int = time.perf_counter()
        return self._solve(x0, ref.x[0], ref.u, phi, gamma, drift, t_start, t_lin, t_int)

    def _solve(self, x0, x_ref0, u_nodes, phi, gamma, drift, t_start, t_lin, t_int) -> MpcStep:
        # condensing (6.48)-(6.50) and the QP (6.51) on one horizon's Φ, Γ, drift
        x0 = np.asarray(x0, float)
        F, G, D = self._condense(phi, gamma, drift)
        u_ff = self._feedforward(u_nodes)
        dx0 = (self.state_error(x0, x_ref0) if self.state_error is not None
               else x0 - x_ref0)
        free_rhs = F @ dx0 + D  # Δx_S with Δu = 0 (fixed inputs have Δu ≡ 0)
        Gf = G[:, self._cols] * self._zs  # columns of the scaled variables z
        N, n, mf = self.N, self.n, self.free.size
        Lw = self._L
        Gw = (Lw @ Gf.reshape(N, n, -1)).reshape(-1, Gf.shape[1])  # Q-weighted rows
        ew = (free_rhs.reshape(N, n) @ Lw.T).reshape(-1)
        H = 2.0 * (Gw.T @ Gw) + self._R2
        H = 0.5 * (H + H.T)
        f = 2.0 * (Gw.T @ ew)
        uf = u_ff[:, self.free].reshape(-1)
        lb = (np.tile(self.u_min[self.free], N) - uf) / self._zs
        ub = (np.tile(self.u_max[self.free], N) - uf) / self._zs
        t_cond = time.perf_counter()
        res = self._qp.solve(H, f, lb, ub)
        t_qp = time.perf_counter()
        du = np.zeros((N, self.m))
        if res.ok and np.all(np.isfinite(res.z)):
            z = np.clip(res.z, lb, ub)  # solver tolerance never leaks past the actuator box
            du[:, self.free] = (z * self._zs).reshape(N, mf)
            cost = float(0.5 * z @ H @ z + f @ z + ew @ ew)
            ok, status = True, res.status
        else:
            z = np.zeros(N * mf)
            cost = float(ew @ ew)
            ok, status = False, res.status if not res.ok else "non-finite solution"
        dx_pred = (free_rhs + Gf @ z).reshape(N, n)
        u = np.clip(u_ff[0] + du[0], self.u_min, self.u_max)
        timings = {"linearize": t_lin - t_start, "integrate": t_int - t_lin,
                   "condense": t_cond - t_int, "qp": t_qp - t_cond, "total": t_qp - t_start}
        return MpcStep(u, du, u_ff, dx_pred, ok, status, res.iterations, cost, timings)
