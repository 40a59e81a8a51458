"""Constraint-tightening gain K_c by LMIs (IBS paper Sec. 4.5, after Alvarado et al. 2022 [32]).

The robust MPC tightens X by H(i) = ⊕_{j<i} A_Kc^j W and U by K_c H(i) (paper eqs. 68-71), so the
gain K_c should make the reach sets H(i) small along the constraint normals ("the gain that makes
the tightened sets largest"). That objective is not convex in K_c; this module solves a convex
surrogate and then picks among its solutions by the exact tightening.

Surrogate (one SDP per contraction rate lambda in a grid; S = S' > 0, Y, tau, gamma):

    minimise   sum_r gamma_x,r / b_x,r^2  +  sum_j gamma_u,j / b_u,j^2              (weighted sum)
    s.t.  [[lambda S, (A S + B Y)'], [A S + B Y, S]]  >= 0                                  (i)
          [[S / sigma, G], [G', diag(tau)]]  >= 0,   sum(tau) <= 1,  tau >= 0                (ii)
          a_r' S a_r <= gamma_x,r                        for every row a_r' x <= b_x,r of X  (iii)
          [[gamma_u,j, c_j' Y], [Y' c_j, S]]  >= 0        for every row c_j' u <= b_u,j of U (iv)

with sigma = 1 / (1 - sqrt(lambda))^2 and K_c = Y S^-1. Meaning, with E(S) = {x : x'S^-1 x <= 1}:

(i)   is A_K S A_K' <= lambda S (Schur complement), i.e. A_K E(S) ⊆ sqrt(lambda) E(S);
(ii)  is G' (S/sigma)^-1 G <= diag(tau), so every w = G s with ||s||_inf <= 1 has
      w'(S/sigma)^-1 w <= s' diag(tau) s <= sum(tau) <= 1: W ⊆ (1 - sqrt(lambda)) E(S)
      (a vertex-free S-procedure for the zonotope W = G B_inf; a box has G = diag(radius)).
      Then A_K E(S) ⊕ W ⊆ E(S): E(S) is robust positive invariant and contains 0, so it contains
      every H(i) (induction on H(i+1) = A_K H(i) ⊕ W);
(iii) bounds the state tightening h_H(i)(a_r) <= h_E(a_r) = sqrt(a_r' S a_r) <= sqrt(gamma_x,r);
(iv)  bounds the input tightening h_{K H(i)}(c_j) <= sqrt(c_j' Y S^-1 Y' c_j) <= sqrt(gamma_u,j).

So the objective is the sum of squared fractions of each constraint that the tightening may
consume, uniformly in i; minimising it enlarges every X ⊖ H(i) and U ⊖ K_c H(i) at once. The
``objective="max"`` variant minimises the largest fraction instead (min t, gamma_r <= t b_r^2).

Because the ellipsoid bound is conservative (by up to a factor ~sqrt(n)) and does not see the
horizon, every SDP solution of the lambda grid is then scored by the *exact* tightening at the
horizon, from support functions (no set is built):

    score(K) = max( max_r h_H(N)(a_r) / b_x,r ,  max_j h_{K H(N-1)}(c_j) / b_u,j )

i.e. the largest fraction of a constraint consumed in the sets that enter Omega_a (eqs. 73-74);
the gain with the smallest score is returned (ties broken by the mean fraction). Rows with
b <= 0 are scored in absolute terms. Extra candidate gains (e.g. the LQR gain) can be passed and
compete on the same score.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from proxops.control.lqr import system_matrices
from proxops.sets import Box, Polytope, Zonotope, tightening_margins
from proxops.sets.support import ConvexSet, support_values
from proxops.validation import InputError, require_choice, require_finite

__all__ = ["GainDesign", "disturbance_generators", "lmi_tightening_gain", "tightening_score"]

DEFAULT_LAMBDAS = (0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.35, 0.5, 0.7, 0.9)


@dataclass(frozen=True)
class GainDesign:
    """Result of :func:`lmi_tightening_gain`.

    ``K`` is the selected gain (u = K x), ``lam`` its contraction rate (``None`` for an extra
    candidate), ``S`` the invariant-ellipsoid matrix (``None`` for an extra candidate), ``score``
    the exact worst tightening fraction (see module doc), ``scores`` every candidate's
    (label, score, mean fraction), ``solve_s`` the wall time.
    """

    K: np.ndarray
    lam: float | None
    S: np.ndarray | None
    score: float
    mean_fraction: float
    scores: list[tuple[str, float, float]] = field(default_factory=list)
    solve_s: float = 0.0


def disturbance_generators(W: ConvexSet) -> np.ndarray:
    """Generator matrix G of a symmetric zonotope G B_inf containing W (0-centred).

    Box: diag(max(|lo|, |hi|)); 0-centred Zonotope: its generators; any other set (or an
    off-centre box/zonotope): the symmetric bounding box from support functions along ±e_i.
    """
    if isinstance(W, Box):
        return np.diag(np.maximum(np.abs(W.lo), np.abs(W.hi)))
    if isinstance(W, Zonotope) and not np.any(W.center):
        return np.array(W.generators, dtype=float)
    n = W.dim
    eye = np.eye(n)
    rho = np.maximum(support_values(W, eye), support_values(W, -eye))
    if not np.all(np.isfinite(rho)):
        raise InputError("W", W, "must be bounded")
    return np.diag(np.maximum(rho, 0.0))


def _fractions(b: np.ndarray, m: np.ndarray) -> np.ndarray:
    return np.where(b > 0, m / np.where(b > 0, b, 1.0), m)


def tightening_score(
    K: ArrayLike, A: np.ndarray, B: np.ndarray, X: Polytope, U: Polytope, W: ConvexSet, N: int
) -> tuple[float, float]:
    """(worst, mean) fraction of the constraints of X and U consumed by H(N) and K H(N-1).

    Exact support-function margins (``tightening_margins``) along the rows of X (after N steps)
    and of U K (after N - 1 steps). Rows with b <= 0 count in absolute terms. Stability of
    A + B K is not checked here (:func:`lmi_tightening_gain` discards unstable candidates).
    """
    K = np.asarray(K, dtype=float)
    A_K = A + B @ K
    mx = tightening_margins(X.A, A_K, W, N)[N]
    mu = tightening_margins(U.A @ K, A_K, W, max(N - 1, 0))[max(N - 1, 0)]
    f = np.concatenate([_fractions(X.b, mx), _fractions(U.b, mu)])
    return float(np.max(f)), float(np.mean(f))


def _sdp_family(A, B, G, Ax, bx, Au, bu, objective, solver):
    """The SDP of the module docstring with lambda as a cvxpy Parameter: compiled once (DPP),
    then solved per lambda by the returned ``solve(lam) -> (K, S) | None``.

    lambda enters as ``lambda S`` in (i) and ``S (1 - sqrt(lambda))^2`` in (ii) (= S / sigma),
    both a parameter times a variable. The solver receives the same problem data as when the
    problem was built per lambda with constants (the gains agree to the last bit, checked in
    tests/test_lmi_sdp_family.py); only cvxpy's canonicalization is no longer repeated.
    """
    import cvxpy as cp

    n, m = B.shape
    S = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    tau = cp.Variable(G.shape[1], nonneg=True)
    lam_p = cp.Parameter(nonneg=True)
    inv_sigma = cp.Parameter(nonneg=True)  # 1 / sigma, sigma = 1 / (1 - sqrt(lambda))^2
    AS = A @ S + B @ Y
    cons = [
        cp.bmat([[lam_p * S, AS.T], [AS, S]]) >> 0,  # (i) lambda-contractive ellipsoid
        cp.bmat([[S * inv_sigma, G], [G.T, cp.diag(tau)]]) >> 0,  # (ii) W in (1-sqrt(lam)) E(S)
        cp.sum(tau) <= 1.0,
        S >> 1e-9 * np.eye(n),
    ]
    prob = cp.Problem(_bounds_objective(cp, S, Y, Ax, bx, Au, bu, objective, cons), cons)

    def solve(lam: float):
        lam_p.value = lam
        inv_sigma.value = 1.0 / (1.0 / (1.0 - np.sqrt(lam)) ** 2)
        try:
            prob.solve(solver=solver)
        except cp.error.SolverError:
            return None
        return _gain_of(prob, S, Y)

    return solve


def _bounds_objective(cp, S, Y, Ax, bx, Au, bu, objective, cons):
    """Constraints (iii)-(iv) of the module docstring (appended to ``cons``) and the objective
    on the scaled bounds: their weighted sum, or their maximum (``objective = "max"``)."""
    wx = 1.0 / np.where(bx > 0, bx, 1.0) ** 2
    wu = 1.0 / np.where(bu > 0, bu, 1.0) ** 2
    gx = cp.hstack([Ax[r] @ S @ Ax[r] for r in range(Ax.shape[0])])  # (iii)
    gu = cp.Variable(Au.shape[0])
    for j in range(Au.shape[0]):
        cj = Au[j][:, None]
        g11 = cp.reshape(gu[j], (1, 1), order="C")
        cons.append(cp.bmat([[g11, cj.T @ Y], [Y.T @ cj, S]]) >> 0)  # (iv)
    if objective == "sum":
        return cp.Minimize(wx @ gx + wu @ gu)
    t = cp.Variable()
    cons += [cp.multiply(wx, gx) <= t, cp.multiply(wu, gu) <= t]
    return cp.Minimize(t)


def _gain_of(prob, S, Y):
    """``(K, S)`` of a solved SDP, or None (not optimal, or S not positive definite)."""
    if prob.status not in ("optimal", "optimal_inaccurate") or S.value is None:
        return None
    Sv = 0.5 * (S.value + S.value.T)
    if np.linalg.eigvalsh(Sv)[0] <= 0:
        return None
    return Y.value @ np.linalg.inv(Sv), Sv


def _solve_sdp(A, B, G, Ax, bx, Au, bu, lam, objective, solver):
    """One SDP of the module docstring built with constants for one lambda (the reference of
    :func:`_sdp_family`; the gain design uses the compiled family)."""
    import cvxpy as cp

    n, m = B.shape
    S = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    tau = cp.Variable(G.shape[1], nonneg=True)
    sigma = 1.0 / (1.0 - np.sqrt(lam)) ** 2
    AS = A @ S + B @ Y
    cons = [
        cp.bmat([[lam * S, AS.T], [AS, S]]) >> 0,  # (i) lambda-contractive ellipsoid
        cp.bmat([[S / sigma, G], [G.T, cp.diag(tau)]]) >> 0,  # (ii) W inside (1-sqrt(lam)) E(S)
        cp.sum(tau) <= 1.0,
        S >> 1e-9 * np.eye(n),
    ]
    prob = cp.Problem(_bounds_objective(cp, S, Y, Ax, bx, Au, bu, objective, cons), cons)
    try:
        prob.solve(solver=solver)
    except cp.error.SolverError:
        return None
    return _gain_of(prob, S, Y)


def lmi_tightening_gain(
    A: ArrayLike,
    B: ArrayLike,
    X: Polytope,
    U: Polytope,
    W: ConvexSet,
    N: int,
    *,
    lambdas: ArrayLike = DEFAULT_LAMBDAS,
    objective: str = "sum",
    extra_candidates: dict[str, ArrayLike] | None = None,
    solver: str = "CLARABEL",
) -> GainDesign:
    """Design K_c (u = K_c x) by the SDP surrogate of the module doc; select by exact tightening.

    ``lambdas`` are the contraction rates tried (each in (0, 1)); ``objective`` is ``"sum"`` or
    ``"max"``; ``extra_candidates`` maps labels to gains that compete on the same exact score.
    Raises :class:`InputError` if no candidate gain is Schur stable.
    """
    t0 = time.perf_counter()
    A, B = system_matrices(A, B)
    n, m = B.shape
    if not isinstance(X, Polytope) or X.dim != n:
        raise InputError("X", X, f"must be a Polytope of dimension {n}")
    if not isinstance(U, Polytope) or U.dim != m:
        raise InputError("U", U, f"must be a Polytope of dimension {m}")
    if getattr(W, "dim", None) != n:
        raise InputError("W", W, f"must be a convex set of dimension {n}")
    if isinstance(N, bool) or int(N) != N or N < 1:
        raise InputError("N", N, "must be an integer >= 1")
    N = int(N)
    lams = np.atleast_1d(require_finite("lambdas", lambdas)).astype(float)
    if lams.size == 0 or np.any(lams <= 0.0) or np.any(lams >= 1.0):
        raise InputError("lambdas", lams, "must be a non-empty list of values in (0, 1)")
    objective = require_choice("objective", objective, ("sum", "max"))
    G = disturbance_generators(W)
    Xn, Un = X.normalize(), U.normalize()
    cands: list[tuple[str, np.ndarray, float | None, np.ndarray | None]] = []
    solve_sdp = _sdp_family(A, B, G, Xn.A, Xn.b, Un.A, Un.b, objective, solver)
    for lam in lams:
        res = solve_sdp(float(lam))
        if res is not None:
            cands.append((f"lmi(lambda={lam:g})", res[0], float(lam), res[1]))
    for label, K in (extra_candidates or {}).items():
        K = require_finite(f"extra_candidates[{label}]", K)
        if K.shape != (m, n):
            raise InputError(f"extra_candidates[{label}]", K, f"must have shape ({m}, {n})")
        cands.append((label, K, None, None))
    best = None
    scores: list[tuple[str, float, float]] = []
    for label, K, lam, S in cands:
        rho = float(np.max(np.abs(np.linalg.eigvals(A + B @ K))))
        if not rho < 1.0:
            scores.append((label, np.inf, np.inf))
            continue
        worst, mean = tightening_score(K, A, B, Xn, Un, W, N)
        scores.append((label, worst, mean))
        if best is None or (worst, mean) < (best[0], best[1]):
            best = (worst, mean, K, lam, S)
    if best is None:
        raise InputError("A, B, W", lams, "no LMI solution with a Schur-stable gain was found")
    return GainDesign(best[2], best[3], best[4], best[0], best[1], scores,
                      time.perf_counter() - t0)
