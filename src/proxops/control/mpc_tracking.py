"""Robust MPC for tracking by constraint tightening (IBS paper Sec. 4.5, eqs. 63-85).

Combines the constraint tightening of Alvarado et al. 2022 (paper ref. [32]) with the MPC for
tracking of Limon et al. 2008 ([33]). Generic in (A, B, X, U, W): units are the caller's (the
IBS controller works in metres and minutes).

Problem P_N(x) (eqs. 63-70), decision (u(0..N-1), theta):

    V_N = sum_{i<N} ||x(i) - x_s||_Q^2 + ||u(i) - u_s||_R^2 + ||x(N) - x_s||_P^2 + ||x_s||_T^2
    x(0) = x,  x(i+1) = A x(i) + B u(i),  (x_s, u_s) = M_theta theta                 (65)-(67)
    x(i) in X ⊖ H(i),        i = 1..N-1  (not i = 0, as the paper notes)           (68)
    u(i) in U ⊖ K_c H(i),    i = 0..N-1                                            (69)
    (x(N), theta) in Omega_a ⊖ L_a(N)                                              (70)

with M_theta an orthonormal basis of ker[A - I, B] (SVD), H(i) = ⊕_{j<i} A_Kc^j W (71),
L(N) = A_Kc^(N-1) W (72; A_Kc = A + B K_c: the deviation at step N caused by a disturbance at
step 0 under the tightening feedback), L_a(N) = [I; 0] L(N), and Omega_a the largest set in
(x, theta) space with (73)-(76):

    x in X ⊖ H(N),   K_t x + L theta in U ⊖ K_c H(N-1),                         (73), (74)
    M_theta theta in lambda_t [(X ⊖ H(N)) x (U ⊖ K_c H(N-1))],                    (75)
    [[A + B K_t, B L], [0, I]] Omega_a ⊕ L_a(N) ⊆ Omega_a,   L = [-K_t, I] M_theta   (76)

computed by the Gilbert-Tan iteration :func:`proxops.sets.max_positive_invariant` with the
(75) rows scaled by lambda_t. Choice (the text reads "lambda_t (X ⊖ H(N)) x (U ⊖ ...)"): the
factor scales both the state and the input part, as in Limon et al. 2008 (lambda Z); scaling
only the state part leaves the input rows of the steady state on the boundary and the set need
not be finitely determined.

Condensed QP (built once per tuning): z = (u(0), ..., u(N-1), theta), x(i) = A^i x + Gamma_i z;

    V_N = 1/2 z'H z + (F x)'z + x'Y x,      G z <= w + E x.

Per step only F x and w + E x change. Rows that are redundant in the joint (z, x) space (one LP
each; then redundant for every x), zero rows and duplicates are removed; single-variable rows
without x become simple bounds and opposite row pairs become two-sided rows (DAQP and OSQP take
lower <= C z <= upper directly).

Control law (:meth:`RobustMpcTracking.step`): solve; on infeasibility or a solver failure apply
the recursive-feasibility candidate of Sec. 4.5.2 -- the previous plan shifted by one, corrected
by the tightening feedback for the measured deviation w = x - x_pred(1),

    u'(i) = u*(i+1) + K_c A_Kc^i w   (i = 0..N-2),   u'(N-1) = K_t x'(N-1) + L theta*,

with x'(N-1) = x*(N) + A_Kc^(N-1) w and the same theta* (with w = 0 this is the plain shift
completed by the terminal law). The event is counted with its reason; the law never raises.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import null_space

from proxops.control.lmi_gain import lmi_tightening_gain
from proxops.control.lqr import check_psd, dlqr, system_matrices
from proxops.control.qp_backends import BACKENDS, BackendResult, make_backend
from proxops.numerics.finite import all_finite
from proxops.sets import (
    EmptySetError,
    LinearMap,
    Polytope,
    max_positive_invariant,
    tightened_sets,
)
from proxops.sets.support import ConvexSet
from proxops.validation import InputError, require_choice, require_finite, require_shape

__all__ = [
    "CondensedQP",
    "RobustMpcTracking",
    "StepInfo",
    "TrackingDesign",
    "condense",
    "steady_state_basis",
    "synthesize_tracking",
]


# ---------------------------------------------------------------------------------- synthesis
@dataclass(frozen=True)
class TrackingDesign:
    """Offline synthesis of the robust MPC for tracking (sets and gains of eqs. 63-76).

    ``state_sets[i]`` = X ⊖ H(i) and ``input_sets[i]`` = U ⊖ K_c H(i) for i = 0..N;
    ``omega_a`` is Omega_a in (x, theta) space (redundant rows removed), ``terminal`` is
    Omega_a ⊖ L_a(N) (eq. 70), ``L_N`` the set L(N) = A_Kc^(N-1) W, ``omega_steps`` the
    determinedness index of the Gilbert-Tan iteration and ``timings`` seconds per phase.
    """

    A: np.ndarray
    B: np.ndarray
    X: Polytope
    U: Polytope
    W: ConvexSet
    N: int
    Q: np.ndarray
    R: np.ndarray
    T: np.ndarray
    P: np.ndarray
    K_t: np.ndarray
    K_c: np.ndarray
    lambda_t: float
    M_theta: np.ndarray
    L: np.ndarray
    state_sets: list[Polytope]
    input_sets: list[Polytope]
    L_N: ConvexSet
    omega_a: Polytope
    terminal: Polytope
    omega_steps: int
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(self.A.shape[0])

    @property
    def m(self) -> int:
        return int(self.B.shape[1])

    @property
    def n_theta(self) -> int:
        return int(self.M_theta.shape[1])

    @property
    def M_x(self) -> np.ndarray:
        return self.M_theta[: self.n]

    @property
    def M_u(self) -> np.ndarray:
        return self.M_theta[self.n :]

    @property
    def A_Kc(self) -> np.ndarray:
        return self.A + self.B @ self.K_c

    @property
    def A_lifted(self) -> np.ndarray:
        """[[A + B K_t, B L], [0, I]] of eq. (76)."""
        n, nt = self.n, self.n_theta
        top = np.hstack([self.A + self.B @ self.K_t, self.B @ self.L])
        return np.vstack([top, np.hstack([np.zeros((nt, n)), np.eye(nt)])])

    @property
    def L_a(self) -> ConvexSet:
        """L_a(N) = [I; 0] L(N): the disturbance of eq. (76) in (x, theta) space."""
        E = np.vstack([np.eye(self.n), np.zeros((self.n_theta, self.n))])
        return LinearMap(E, self.L_N)

    @property
    def synthesis_s(self) -> float:
        return float(self.timings.get("total", 0.0))


def steady_state_basis(A: ArrayLike, B: ArrayLike, tol: float | None = None) -> np.ndarray:
    """M_theta: orthonormal basis (n + m, n_theta) of ker[A - I, B] (paper eq. 67), by SVD."""
    A, B = system_matrices(A, B)
    n = A.shape[0]
    M = null_space(np.hstack([A - np.eye(n), B]), rcond=tol)
    if M.shape[1] == 0:
        raise InputError("A, B", (A, B), "ker[A - I, B] is trivial: no steady state to track")
    return M


def _gain(field: str, K: ArrayLike, m: int, n: int) -> np.ndarray:
    K = require_finite(field, K)
    if K.shape != (m, n):
        raise InputError(field, K, f"must have shape ({m}, {n})")
    return np.array(K, dtype=float)


def _check_set(field: str, S: object, n: int, polytope: bool) -> None:
    if polytope and not isinstance(S, Polytope):
        raise InputError(field, S, "must be a Polytope")
    if not (hasattr(S, "dim") and hasattr(S, "support")):
        raise InputError(field, S, "must be a convex set with `dim` and `support(d)`")
    if S.dim != n:  # type: ignore[attr-defined]
        raise InputError(f"{field}.dim", S.dim, f"must equal {n}")  # type: ignore[attr-defined]


def synthesize_tracking(
    A: ArrayLike,
    B: ArrayLike,
    X: Polytope,
    U: Polytope,
    W: ConvexSet,
    N: int,
    Q: ArrayLike,
    R: ArrayLike,
    T: ArrayLike,
    *,
    lambda_t: float = 0.99,
    K_c: ArrayLike | None = None,
    K_t: ArrayLike | None = None,
    P: ArrayLike | None = None,
    max_iter: int = 500,
    tol: float = 1e-9,
) -> TrackingDesign:
    """Compute the sets and gains of the robust MPC for tracking (module doc, eqs. 67-76).

    Defaults: K_t and P from the discrete LQR with (Q, R) (paper Sec. 4.5.3), K_c from
    :func:`proxops.control.lmi_gain.lmi_tightening_gain`. Raises :class:`InputError` for bad
    inputs and :class:`EmptySetError` naming the empty set and the step (tightened X or U at
    step i, Omega_a at an iteration step, or the terminal set Omega_a ⊖ L_a(N) at step N).
    """
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    A, B = system_matrices(A, B)
    n, m = B.shape
    _check_set("X", X, n, True)
    _check_set("U", U, m, True)
    _check_set("W", W, n, False)
    if isinstance(N, bool) or not isinstance(N, int | np.integer) or N < 1:
        raise InputError("N", N, "must be an integer >= 1")
    N = int(N)
    Q = check_psd("Q", Q, n, definite=False)
    R = check_psd("R", R, m, definite=True)
    T = check_psd("T", T, n, definite=False)
    lam = float(require_finite("lambda_t", lambda_t))
    if not 0.0 < lam < 1.0:
        raise InputError("lambda_t", lam, "must lie in the open interval (0, 1)")
    if np.linalg.matrix_rank(B) < m:
        raise InputError("B", B, "must have full column rank")

    t0 = time.perf_counter()
    if (K_t is None) != (P is None):
        lq = dlqr(A, B, Q, R)
        K_t = lq.K if K_t is None else _gain("K_t", K_t, m, n)
        P = lq.P if P is None else check_psd("P", P, n, definite=True)
    elif K_t is None:
        lq = dlqr(A, B, Q, R)
        K_t, P = lq.K, lq.P
    else:
        K_t = _gain("K_t", K_t, m, n)
        P = check_psd("P", P, n, definite=True)
    rho_t = float(np.max(np.abs(np.linalg.eigvals(A + B @ K_t))))
    if not rho_t < 1.0:
        raise InputError("K_t", K_t, f"A + B K_t must be Schur stable (rho = {rho_t:.6g})")
    timings["lqr"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    if K_c is None:
        K_c = lmi_tightening_gain(A, B, X, U, W, N).K
    else:
        K_c = _gain("K_c", K_c, m, n)
    A_Kc = A + B @ K_c
    rho_c = float(np.max(np.abs(np.linalg.eigvals(A_Kc))))
    if not rho_c < 1.0:
        raise InputError("K_c", K_c, f"A + B K_c must be Schur stable (rho = {rho_c:.6g})")
    timings["lmi_gain"] = time.perf_counter() - t0

    # eqs. (68)-(71): X ⊖ H(i), U ⊖ K_c H(i), i = 0..N (EmptySetError names set and step)
    t0 = time.perf_counter()
    ts = tightened_sets(X, A_Kc, W, N, K=K_c, U=U)
    states, inputs = ts.states, ts.inputs
    assert inputs is not None
    timings["tightening"] = time.perf_counter() - t0

    # eq. (67) and L = [-K_t, I] M_theta
    M_theta = steady_state_basis(A, B)
    nt = M_theta.shape[1]
    M_x, M_u = M_theta[:n], M_theta[n:]
    L = -K_t @ M_x + M_u

    # eq. (72): L(N) = A_Kc^(N-1) W
    L_N: ConvexSet = LinearMap(np.linalg.matrix_power(A_Kc, N - 1), W)
    E = np.vstack([np.eye(n), np.zeros((nt, n))])
    L_a = LinearMap(E, L_N)

    # eqs. (73)-(76): Omega_a by Gilbert-Tan in (x, theta) space
    t0 = time.perf_counter()
    XN, UN1 = states[N], inputs[N - 1]
    A_a = np.block([[A + B @ K_t, B @ L], [np.zeros((nt, n)), np.eye(nt)]])
    cons = Polytope(
        np.vstack([
            np.hstack([XN.A, np.zeros((XN.n_constraints, nt))]),  # (73)
            np.hstack([UN1.A @ K_t, UN1.A @ L]),  # (74)
        ]),
        np.concatenate([XN.b, UN1.b]),
    )
    adm = Polytope(
        np.vstack([
            np.hstack([np.zeros((XN.n_constraints, n)), XN.A @ M_x]),  # (75), state part
            np.hstack([np.zeros((UN1.n_constraints, n)), UN1.A @ M_u]),  # (75), input part
        ]),
        np.concatenate([XN.b, UN1.b]),
    )
    omega_name = "Omega_a (robust invariant set for tracking, eqs. 73-76)"
    try:
        omega, steps = max_positive_invariant(
            A_a, cons, L_a, terminal=adm, lambda_scale=lam, max_iter=max_iter, tol=tol,
            reduce=True, return_steps=True,
        )
    except EmptySetError as exc:
        detail = exc.rule.split("(", 1)[1].rstrip(")") if "(" in exc.rule else ""
        raise EmptySetError(omega_name, exc.step, detail) from exc
    if omega.is_empty():
        raise EmptySetError(omega_name, steps)
    timings["omega_a"] = time.perf_counter() - t0

    # eq. (70): Omega_a ⊖ L_a(N)
    terminal = omega.minus(L_a)
    if terminal.is_empty():
        raise EmptySetError("terminal set Omega_a ⊖ L_a(N)", N)
    timings["total"] = time.perf_counter() - t_start
    return TrackingDesign(
        A, B, X, U, W, N, Q, R, T, P, K_t, K_c, lam, M_theta, L, states, inputs, L_N, omega,
        terminal, int(steps), timings,
    )


# ---------------------------------------------------------------------------------- condensing
@dataclass(frozen=True)
class CondensedQP:
    """Condensed P_N(x): min 1/2 z'Hz + (F x)'z + x'Y x  s.t.  G z <= w + E x.

    ``G, w, E`` are the reduced rows (normalized). The backend form splits them into simple
    bounds ``lb <= z[:n_b] <= ub`` and general rows ``lower <= C z <= upper`` with
    ``upper = wu + Eu x`` and ``lower = wl + El x`` (``wl = -inf`` where a row has no lower
    side). ``n_rows_full`` is the row count before reduction.
    """

    H: np.ndarray
    F: np.ndarray
    Y: np.ndarray
    G: np.ndarray
    w: np.ndarray
    E: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    C: np.ndarray
    wu: np.ndarray
    Eu: np.ndarray
    wl: np.ndarray
    El: np.ndarray
    n_rows_full: int
    reduce_s: float

    @property
    def n_z(self) -> int:
        return int(self.H.shape[0])


def _prediction_matrices(d: TrackingDesign) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Phi_i = A^i and Gamma_i with x(i) = Phi_i x + Gamma_i z, i = 0..N."""
    n, m, N, nt = d.n, d.m, d.N, d.n_theta
    nz = N * m + nt
    Phi = [np.eye(n)]
    Gam = [np.zeros((n, nz))]
    for i in range(N):
        Phi.append(d.A @ Phi[-1])
        G = d.A @ Gam[-1]
        G[:, i * m : (i + 1) * m] += d.B
        Gam.append(G)
    return Phi, Gam


def condense(design: TrackingDesign, *, reduce: bool = True, tol: float = 1e-9) -> CondensedQP:
    """Build the condensed QP of ``design`` once (module doc); optionally drop redundant rows."""
    d = design
    n, m, N, nt = d.n, d.m, d.N, d.n_theta
    nz = N * m + nt
    Phi, Gam = _prediction_matrices(d)
    S_th = np.zeros((nt, nz))
    S_th[:, N * m :] = np.eye(nt)
    S_xs, S_us = d.M_x @ S_th, d.M_u @ S_th

    # cost (63): 1/2 z'Hz + x'F'z + x'Yx
    H = np.zeros((nz, nz))
    F = np.zeros((nz, n))
    Y = np.zeros((n, n))
    for i in range(N):
        D = Gam[i] - S_xs
        Su = np.zeros((m, nz))
        Su[:, i * m : (i + 1) * m] = np.eye(m)
        V = Su - S_us
        H += D.T @ d.Q @ D + V.T @ d.R @ V
        F += D.T @ d.Q @ Phi[i]
        Y += Phi[i].T @ d.Q @ Phi[i]
    D = Gam[N] - S_xs
    H += D.T @ d.P @ D + S_xs.T @ d.T @ S_xs
    F += D.T @ d.P @ Phi[N]
    Y += Phi[N].T @ d.P @ Phi[N]
    H, F = 2.0 * H, 2.0 * F
    H = 0.5 * (H + H.T)

    rows_G, rows_w, rows_E = [], [], []
    for i in range(1, N):  # (68), i = 1..N-1
        Xi = d.state_sets[i]
        rows_G.append(Xi.A @ Gam[i])
        rows_w.append(Xi.b)
        rows_E.append(-Xi.A @ Phi[i])
    for i in range(N):  # (69), i = 0..N-1
        Ui = d.input_sets[i]
        Gi = np.zeros((Ui.n_constraints, nz))
        Gi[:, i * m : (i + 1) * m] = Ui.A
        rows_G.append(Gi)
        rows_w.append(Ui.b)
        rows_E.append(np.zeros((Ui.n_constraints, n)))
    Tx, Tt = d.terminal.A[:, :n], d.terminal.A[:, n:]  # (70)
    rows_G.append(Tx @ Gam[N] + Tt @ S_th)
    rows_w.append(d.terminal.b)
    rows_E.append(-Tx @ Phi[N])
    G = np.vstack(rows_G)
    w = np.concatenate(rows_w)
    E = np.vstack(rows_E)
    n_full = G.shape[0]

    t0 = time.perf_counter()
    joint = Polytope(np.hstack([G, -E]), w)  # rows G z - E x <= w in (z, x) space
    joint = joint.remove_redundant(tol=tol) if reduce else _drop_trivial(joint)
    if joint.is_empty():
        raise EmptySetError("condensed QP feasible set (z, x)", None)
    G, E, w = joint.A[:, :nz], -joint.A[:, nz:], joint.b
    reduce_s = time.perf_counter() - t0
    lb, ub, C, wu, Eu, wl, El = _split_rows(G, w, E)
    return CondensedQP(H, F, Y, G, w, E, lb, ub, C, wu, Eu, wl, El, n_full, reduce_s)


def _drop_trivial(P: Polytope) -> Polytope:
    """Normalize and drop all-zero rows (and exact duplicates) without LPs."""
    Pn = P.normalize()
    nrm = np.linalg.norm(Pn.A, axis=1)
    keep = nrm > 0
    if np.any(Pn.b[~keep] < 0):
        return Polytope.empty(P.dim)
    A, b = Pn.A[keep], Pn.b[keep]
    _, idx = np.unique(np.round(np.hstack([A, b[:, None]]), 12), axis=0, return_index=True)
    idx = np.sort(idx)
    return Polytope(A[idx], b[idx])


def _split_rows(G, w, E, tol: float = 1e-12):
    """Split G z <= w + E x into simple bounds and (two-sided) general rows."""
    nz = G.shape[1]
    lb, ub = np.full(nz, -np.inf), np.full(nz, np.inf)
    general = []
    for r in range(G.shape[0]):
        nzr = np.flatnonzero(np.abs(G[r]) > tol)
        if nzr.size == 1 and not np.any(np.abs(E[r]) > tol):
            j = nzr[0]
            a = G[r, j]
            if a > 0:
                ub[j] = min(ub[j], w[r] / a)
            else:
                lb[j] = max(lb[j], w[r] / a)
        else:
            general.append(r)
    general = np.array(general, dtype=int)
    # bounds are given for the leading variables z[:n_b] (DAQP convention)
    bounded = np.flatnonzero(np.isfinite(lb) | np.isfinite(ub))
    nb = int(bounded[-1]) + 1 if bounded.size else 0
    lb, ub = lb[:nb], ub[:nb]
    # pair opposite rows: (g, e) and (-g, -e) -> lower <= g z <= upper
    Gg, wg, Eg = G[general], w[general], E[general]
    used = np.zeros(general.size, dtype=bool)
    C, wu, Eu, wl, El = [], [], [], [], []
    key = {tuple(np.round(np.hstack([Gg[k], Eg[k]]), 10)): k for k in range(general.size)}
    for k in range(general.size):
        if used[k]:
            continue
        used[k] = True
        j = key.get(tuple(np.round(-np.hstack([Gg[k], Eg[k]]), 10)))
        C.append(Gg[k])
        wu.append(wg[k])
        Eu.append(Eg[k])
        if j is not None and not used[j]:
            used[j] = True
            wl.append(-wg[j])
            El.append(-Eg[j])
        else:
            wl.append(-np.inf)
            El.append(np.zeros_like(Eg[k]))
    n = E.shape[1]
    C = np.array(C).reshape(-1, nz)
    return (lb, ub, C, np.array(wu), np.array(Eu).reshape(-1, n), np.array(wl),
            np.array(El).reshape(-1, n))


# ---------------------------------------------------------------------------------- control law
@dataclass(frozen=True)
class StepInfo:
    """What :meth:`RobustMpcTracking.step` did: solve time [s], solver status, optimal (or
    candidate) cost V_N, artificial reference theta and (x_s, u_s), and whether the fallback
    candidate was applied (with its reason)."""

    solve_time: float
    status: str
    cost: float
    theta: np.ndarray
    x_s: np.ndarray
    u_s: np.ndarray
    fallback: bool
    reason: str = ""
    iterations: int = 0
    plan: np.ndarray | None = None


@nb.njit(cache=True)
def _tracking_cost(z: np.ndarray, H: np.ndarray, F: np.ndarray, x: np.ndarray, c: np.ndarray,
                   Y: np.ndarray, ref_const: float) -> float:
    """V_N(x; z) of eq. (63) as :meth:`RobustMpcTracking.cost` forms it in numpy,
    ``0.5 z'H z + (F x + c_f)'z + x'Y x + ref_const`` with ``c_f = c[:n_z]``: the same
    products in the same order (each numpy's BLAS call: ``np.dot`` of C-ordered float
    arrays), without six numpy dispatches (~10 -> ~1 us per step)."""
    t_h = np.dot(np.dot(0.5 * z, H), z)
    t_f = np.dot(np.dot(F, x) + c[: z.shape[0]], z)
    t_y = np.dot(np.dot(x, Y), x)
    return t_h + t_f + t_y + ref_const


@nb.njit(cache=True)
def _reference_terms(c: np.ndarray, nz: int, nt: int, ref_gain: np.ndarray, xr: np.ndarray,
                     T: np.ndarray) -> float:
    """The reference's terms of eq. (63) as :meth:`RobustMpcTracking.set_reference` forms
    them in numpy: ``c[nz - nt : nz] = (-2 M_x' T) x_r`` (the linear term on theta) and the
    returned constant ``x_r' T x_r``, with numpy's BLAS calls (``np.dot``, C-ordered)."""
    c[nz - nt : nz] = np.dot(ref_gain, xr)
    return np.dot(np.dot(xr, T), xr)


class RobustMpcTracking:
    """Robust MPC for tracking (module doc). Build from the problem data or a design.

    ``RobustMpcTracking(A, B, X, U, W, N, Q, R, T, lambda_t=0.99, K_c=None, K_t=None, P=None,
    backend="daqp")`` runs :func:`synthesize_tracking` and :func:`condense`;
    :meth:`from_design` reuses an existing design. :meth:`step` is the control law.
    """

    def __init__(
        self,
        A: ArrayLike,
        B: ArrayLike,
        X: Polytope,
        U: Polytope,
        W: ConvexSet,
        N: int,
        Q: ArrayLike,
        R: ArrayLike,
        T: ArrayLike,
        *,
        lambda_t: float = 0.99,
        K_c: ArrayLike | None = None,
        K_t: ArrayLike | None = None,
        P: ArrayLike | None = None,
        backend: str = "daqp",
        reduce: bool = True,
        backend_options: dict[str, Any] | None = None,
    ) -> None:
        require_choice("backend", backend, tuple(BACKENDS))
        t0 = time.perf_counter()
        design = synthesize_tracking(A, B, X, U, W, N, Q, R, T, lambda_t=lambda_t, K_c=K_c,
                                     K_t=K_t, P=P)
        self._init(design, backend, reduce, backend_options, t0)

    @classmethod
    def from_design(
        cls,
        design: TrackingDesign,
        *,
        backend: str = "daqp",
        reduce: bool = True,
        qp: CondensedQP | None = None,
        backend_options: dict[str, Any] | None = None,
    ) -> RobustMpcTracking:
        """Controller for an existing :class:`TrackingDesign` (and optionally its QP)."""
        if not isinstance(design, TrackingDesign):
            raise InputError("design", design, "must be a TrackingDesign")
        require_choice("backend", backend, tuple(BACKENDS))
        self = cls.__new__(cls)
        self._init(design, backend, reduce, backend_options, time.perf_counter(), qp)
        return self

    def _init(self, design, backend, reduce, backend_options, t0, qp=None):
        self.design = design
        self.qp = condense(design, reduce=reduce) if qp is None else qp
        q = self.qp
        # one matvec per step: [f; upper; lower] = Mx x + c
        self._Mx = np.ascontiguousarray(np.vstack([q.F, q.Eu, q.El]))
        self._c = np.concatenate([np.zeros(q.n_z), q.wu, q.wl])
        self._ref_const = 0.0
        # -2 M_x' T of set_reference, formed once: (-2 M_x') T is the same product, so the
        # linear term (-2 M_x' T) x_r is the same to the last bit as forming it per call
        self._ref_gain = -2.0 * design.M_x.T @ design.T
        self.x_ref = np.zeros(design.n)
        # per-step constants of step() / set_reference() (the design's properties, read once)
        self._n, self._nz, self._nt = design.n, q.n_z, design.n_theta
        self._nm = design.N * design.m
        self._plan_shape = (design.N, design.m)
        self._M_x, self._M_u = design.M_x, design.M_u
        self._nu = q.C.shape[0]
        self.backend_name = backend
        self.backend = make_backend(backend, q.H, q.C, q.lb, q.ub, **(backend_options or {}))
        d = design
        self._AKc_pows = [np.linalg.matrix_power(d.A_Kc, i) for i in range(d.N)]
        self._Ubox = _box_of(d.U)
        self.synthesis_s = d.synthesis_s + (time.perf_counter() - t0 if qp is None else 0.0)
        self._cvx = None
        # the compiled V_N needs C-ordered matrices (its products are then numpy's BLAS calls)
        self._cost_compiled = all(a.flags.c_contiguous and a.dtype == np.float64
                                  for a in (q.H, q.F, q.Y, self._c))
        self._T = np.asarray(design.T)
        self._ref_compiled = all(a.flags.c_contiguous and a.dtype == np.float64
                                 for a in (self._ref_gain, self._T, self._c))
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget the stored plan and the fallback history."""
        self._plan: np.ndarray | None = None  # last applied plan z
        self._plan_x: np.ndarray | None = None
        self.n_steps = 0
        self.fallback_count = 0
        self.fallback_events: list[tuple[int, str]] = []

    @property
    def n_theta(self) -> int:
        return self.design.n_theta

    def set_reference(self, x_ref: ArrayLike | None) -> None:
        """Track the equilibrium target ``x_r`` of eq. (63), ``||x_s - x_r||_T^2`` (None: 0).

        Only the linear term of the cost changes (f += -2 M_x' T x_r on theta): the
        constraints, hence the recursive feasibility, do not depend on the reference
        (Limon et al. 2008), so it may change at any step.
        """
        nz, n = self._nz, self._n
        self._c[:nz] = 0.0
        self._ref_const = 0.0
        if x_ref is None:
            self.x_ref = np.zeros(n)
            return
        xr = x_ref
        if not (type(xr) is np.ndarray and xr.dtype == np.float64 and xr.shape == (n,)
                and xr.flags.c_contiguous and all_finite(xr)):  # the fast path's test;
            xr = np.ascontiguousarray(require_shape("x_ref", x_ref, (n,)))  # else convert
        self.x_ref = xr.copy()
        if self._ref_compiled:  # the two lines below in one compiled call, bit for bit
            self._ref_const = _reference_terms(self._c, nz, self._nt, self._ref_gain, xr,
                                               self._T)
            return
        self._c[nz - self._nt : nz] = self._ref_gain @ xr  # -2 M_x' T x_r
        self._ref_const = float(xr @ self._T @ xr)

    def qp_vectors(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f, lower, upper) of the backend QP at state x."""
        v = self._Mx @ x + self._c
        nz, nu = self._nz, self._nu
        return v[:nz], v[nz + nu :], v[nz : nz + nu]

    def cost(self, z: np.ndarray, x: np.ndarray) -> float:
        """V_N(x; z) of eq. (63) (including the constant x'Y x and the reference terms)."""
        q = self.qp
        if self._cost_compiled and z.dtype == np.float64 and x.dtype == np.float64:
            return _tracking_cost(z, q.H, q.F, x, self._c, q.Y, self._ref_const)
        nz = self._nz
        return float(0.5 * z @ q.H @ z + (q.F @ x + self._c[:nz]) @ z + x @ q.Y @ x
                     + self._ref_const)

    def solve(self, x: ArrayLike) -> BackendResult:
        """Solve P_N(x) with the configured backend (no fallback, no state change)."""
        return self._solve(self._check_x(x))

    def _solve(self, x: np.ndarray) -> BackendResult:
        f, lo, up = self.qp_vectors(x)
        return self.backend.solve(f, lo, up)

    def _check_x(self, x: ArrayLike) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (self._n,) or not all_finite(x):
            raise InputError("x", x, f"must be a finite vector of shape ({self._n},)")
        return x

    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(u plan (N, m), theta) from a decision vector z."""
        d = self.design
        return z[: d.N * d.m].reshape(d.N, d.m), z[d.N * d.m :]

    def predict(self, z: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Nominal states x(0..N) (N + 1, n) of plan z from x (eq. 66)."""
        d = self.design
        u, _ = self.split(z)
        xs = np.empty((d.N + 1, d.n))
        xs[0] = x
        for i in range(d.N):
            xs[i + 1] = d.A @ xs[i] + d.B @ u[i]
        return xs

    def shifted_candidate(self, x: np.ndarray) -> np.ndarray | None:
        """The recursive-feasibility candidate of Sec. 4.5.2 from the stored plan (module doc)."""
        if self._plan is None or self._plan_x is None:
            return None
        d = self.design
        u, theta = self.split(self._plan)
        xs = self.predict(self._plan, self._plan_x)
        w = x - xs[1]
        un = np.empty_like(u)
        for i in range(d.N - 1):
            un[i] = u[i + 1] + d.K_c @ (self._AKc_pows[i] @ w)
        x_last = xs[d.N] + self._AKc_pows[d.N - 1] @ w
        un[d.N - 1] = d.K_t @ x_last + d.L @ theta
        return np.concatenate([un.ravel(), theta])

    # ------------------------------------------------------------------ control law
    def step(self, x: ArrayLike) -> tuple[np.ndarray, StepInfo]:
        """Control law kappa_N(x): first input of the optimal plan, or the fallback candidate.

        Never raises for a finite x of the right shape: an infeasible QP or a solver failure
        applies :meth:`shifted_candidate` (or, with no stored plan, the terminal law u = K_t x
        clipped to the bounding box of U) and is recorded in ``fallback_count`` and
        ``fallback_events`` (step index, reason).
        """
        x = self._check_x(x)
        d = self.design
        try:
            res = self._solve(x)
        except Exception as exc:  # a backend must not take the control law down
            res = BackendResult(None, False, f"error: {type(exc).__name__}: {exc}", 0, 0.0)
        k = self.n_steps
        self.n_steps += 1
        z = res.z
        if res.ok and z is not None and all_finite(z):
            self._plan, self._plan_x = z, x
            nm = self._nm  # split(z), with the design's sizes read once
            u_plan, theta = z[:nm].reshape(self._plan_shape), z[nm:]
            return u_plan[0].copy(), StepInfo(
                res.solve_time, res.status, self.cost(z, x), theta.copy(), self._M_x @ theta,
                self._M_u @ theta, False, "", res.iterations, u_plan.copy(),
            )
        reason = f"solver status {res.status}"
        self.fallback_count += 1
        z = self.shifted_candidate(x)
        if z is None:
            u0 = d.K_t @ x
            if self._Ubox is not None:
                u0 = np.clip(u0, self._Ubox[0], self._Ubox[1])
            reason += "; no stored plan: terminal law K_t x (clipped to U)"
            self.fallback_events.append((k, reason))
            th = np.zeros(d.n_theta)
            return u0, StepInfo(res.solve_time, res.status, float("nan"), th, d.M_x @ th,
                                d.M_u @ th, True, reason, res.iterations, None)
        reason += "; applied shifted candidate"
        self.fallback_events.append((k, reason))
        self._plan, self._plan_x = z, x
        u_plan, theta = self.split(z)
        return u_plan[0].copy(), StepInfo(
            res.solve_time, res.status, self.cost(z, x), theta.copy(), d.M_x @ theta,
            d.M_u @ theta, True, reason, res.iterations, u_plan.copy(),
        )

    # ------------------------------------------------------------------ cvxpy cross-check
    def cvxpy_problem(self):
        """The uncondensed P_N(x) (eqs. 63-70, states as variables) as a cvxpy problem with a
        Parameter for x and one for the reference x_r, compiled once; returns (problem,
        x_param, u_var, theta_var, x_ref_param)."""
        if self._cvx is not None:
            return self._cvx
        import cvxpy as cp

        d = self.design
        n, m, N, nt = d.n, d.m, d.N, d.n_theta
        x0 = cp.Parameter(n, name="x0")
        xr = cp.Parameter(n, name="x_ref")
        xs = cp.Variable((N + 1, n))
        u = cp.Variable((N, m))
        th = cp.Variable(nt)
        x_s, u_s = d.M_x @ th, d.M_u @ th  # (67)
        cons = [xs[0] == x0]  # (65)
        cost = 0
        for i in range(N):
            cons.append(xs[i + 1] == d.A @ xs[i] + d.B @ u[i])  # (66)
            cons.append(d.input_sets[i].A @ u[i] <= d.input_sets[i].b)  # (69)
            if i >= 1:
                cons.append(d.state_sets[i].A @ xs[i] <= d.state_sets[i].b)  # (68)
            cost += cp.quad_form(xs[i] - x_s, d.Q) + cp.quad_form(u[i] - u_s, d.R)
        cons.append(d.terminal.A @ cp.hstack([xs[N], th]) <= d.terminal.b)  # (70)
        cost += cp.quad_form(xs[N] - x_s, cp.psd_wrap(d.P)) + cp.quad_form(x_s - xr, d.T)  # (63)
        prob = cp.Problem(cp.Minimize(cost), cons)
        self._cvx = (prob, x0, u, th, xr)
        return self._cvx

    def cvxpy_reference(self, x: ArrayLike, *, solver: str = "CLARABEL",
                        **solver_options: Any) -> tuple[np.ndarray | None, float, str]:
        """Solve the uncondensed problem with cvxpy (cross-check only, never in the loop).

        Returns (z = (u, theta) or None, optimal cost V_N, cvxpy status).
        """
        x = self._check_x(x)
        prob, x0, u, th, xr = self.cvxpy_problem()
        x0.value = x
        xr.value = self.x_ref
        opts: dict[str, Any] = {}
        if solver.upper() == "CLARABEL" and not solver_options:
            opts = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}
        opts.update(solver_options)
        prob.solve(solver=solver, **opts)
        if prob.status not in ("optimal", "optimal_inaccurate") or u.value is None:
            return None, float("nan"), str(prob.status)
        return np.concatenate([u.value.ravel(), th.value]), float(prob.value), str(prob.status)


def _box_of(U: Polytope) -> tuple[np.ndarray, np.ndarray] | None:
    """(lo, hi) if U is an axis-aligned box given by unit rows, else None."""
    A, b = U.normalize().A, U.normalize().b
    m = U.dim
    lo, hi = np.full(m, -np.inf), np.full(m, np.inf)
    for a, bi in zip(A, b):
        j = np.flatnonzero(np.abs(a) > 1e-12)
        if j.size != 1:
            return None
        j = j[0]
        if a[j] > 0:
            hi[j] = min(hi[j], bi / a[j])
        else:
            lo[j] = max(lo[j], bi / a[j])
    return lo, hi

