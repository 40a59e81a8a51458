"""Constraint tightening and (robust) positive invariant sets, by support functions and LPs.

Notation (Urrios et al. 2024, eqs. 68-76; Chisci, Rossiter & Zappa 2001): the nominal closed loop
is A_K = A + B K and the disturbance w lies in W. The disturbance reach set

    H(i) = ⊕_{j=0}^{i-1} A_K^j W,        H(0) = {0},

bounds the deviation after i steps, and the tightened constraints are X ⊖ H(i) and U ⊖ K H(i).
With support functions, for every row a of X:

    h_{H(i)}(a) = sum_{j<i} h_W((A_K^j)^T a),

so tightening is one vectorized support evaluation per step (no set is ever built).

The maximal robust positive invariant set of x+ = A x + w, w in W, inside a polytope X is

    O_inf = {x : A^k x in X ⊖ H_A(k) for all k >= 0},   H_A(k) = ⊕_{j<k} A^j W.

It is computed by the Gilbert-Tan iteration (Gilbert & Tan 1991, Alg. 3.2; robust version
Kolmanovsky & Gilbert 1998, Alg. 6.1 / Thm 4.1): O_k adds the rows F A^k x <= g - h_{H_A(k)}(F^T);
if every row of step k+1 is redundant for O_k then O_{k+1} = O_k and O_k = O_inf (finite
determination). Redundancy is decided by one LP per row (all of them on one warm-started
model of the current set, :class:`~proxops.sets._lp.SupportLp`); no vertex is ever
enumerated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from proxops.sets._lp import INFEASIBLE, SupportLp, lp_feasible, lp_max
from proxops.sets.box import Box
from proxops.sets.errors import EmptySetError, NotFinitelyDeterminedError, UnboundedSetError
from proxops.sets.polytope import Polytope
from proxops.sets.support import ConvexSet, LinearMap, MinkowskiSum, support_values
from proxops.sets.zonotope import Zonotope
from proxops.validation import InputError, require_finite, require_positive

__all__ = [
    "TightenedSets",
    "disturbance_reach_set",
    "is_invariant",
    "max_positive_invariant",
    "tightened_sets",
    "tightening_margins",
]


def _square(field: str, M: ArrayLike, n: int) -> np.ndarray:
    M = require_finite(field, M)
    if M.shape != (n, n):
        raise InputError(field, M, f"must have shape ({n}, {n})")
    return M


def _check_dim(field: str, S: object, n: int) -> None:
    if not (hasattr(S, "dim") and hasattr(S, "support")):
        raise InputError(field, S, "must be a convex set with `dim` and `support(d)`")
    if S.dim != n:  # type: ignore[attr-defined]
        raise InputError(f"{field}.dim", S.dim, f"must equal {n}")  # type: ignore[attr-defined]


def disturbance_reach_set(A_K: ArrayLike, W: ConvexSet, i: int) -> ConvexSet:
    """H(i) = ⊕_{j<i} A_K^j W as a set with a support function.

    A :class:`Box` or :class:`Zonotope` W gives an exact :class:`Zonotope` (generators
    concatenated, i * p of them); any other W gives a lazy ``MinkowskiSum`` of ``LinearMap`` s.
    H(0) = {0}.
    """
    n = W.dim
    A_K = _square("A_K", A_K, n)
    if int(i) != i or i < 0:
        raise InputError("i", i, "must be an integer >= 0")
    if i == 0:
        return Zonotope(np.zeros(n))
    powers = [np.eye(n)]
    for _ in range(1, int(i)):
        powers.append(A_K @ powers[-1])
    if isinstance(W, Box | Zonotope):
        Z = W.to_zonotope() if isinstance(W, Box) else W
        return Zonotope(
            sum(M @ Z.center for M in powers), np.hstack([M @ Z.generators for M in powers])
        )
    return MinkowskiSum(*[LinearMap(M, W) for M in powers])


def tightening_margins(F: ArrayLike, A_K: ArrayLike, W: ConvexSet, N: int) -> np.ndarray:
    """Support of H(i) along the rows f_r of F, for i = 0..N: array (N+1, m).

    margins[i, r] = h_{H(i)}(f_r) = sum_{j<i} h_W((A_K^j)^T f_r), accumulated step by step
    (one vectorized ``support_many`` of W per step; this is the tightening hot path).
    """
    n = W.dim
    F = require_finite("F", F)
    if F.ndim != 2 or F.shape[1] != n:
        raise InputError("F", F, f"must have shape (m, {n})")
    A_K = _square("A_K", A_K, n)
    if int(N) != N or N < 0:
        raise InputError("N", N, "must be an integer >= 0")
    out = np.zeros((int(N) + 1, F.shape[0]))
    D = np.array(F, dtype=float)  # rows f^T A_K^j = ((A_K^j)^T f)^T
    for i in range(1, int(N) + 1):
        out[i] = out[i - 1] + support_values(W, D)
        D = D @ A_K
    return out


@dataclass(frozen=True)
class TightenedSets:
    """Tightened constraint sets: ``states[i]`` = X ⊖ H(i) and ``inputs[i]`` = U ⊖ K H(i).

    Both lists have N + 1 entries, i = 0..N; ``inputs`` is ``None`` when no K, U were given.
    """

    states: list[Polytope]
    inputs: list[Polytope] | None = None


def tightened_sets(
    X: Polytope,
    A_K: ArrayLike,
    W: ConvexSet,
    N: int,
    K: ArrayLike | None = None,
    U: Polytope | None = None,
    *,
    check_empty: bool = True,
) -> TightenedSets:
    """X ⊖ H(i) (and U ⊖ K H(i) if K and U are given) for i = 0..N, by support functions.

    Row-wise: b_r - h_{H(i)}(a_r) for X, and b_r - h_{H(i)}(K^T a_r) for U (exact Pontryagin
    differences; Kolmanovsky & Gilbert 1998, Thm 2.3). With ``check_empty`` (default) an
    :class:`EmptySetError` names the first empty set and its step i.
    """
    if not isinstance(X, Polytope):
        raise InputError("X", X, "must be a Polytope")
    n = X.dim
    _check_dim("W", W, n)
    A_K = _square("A_K", A_K, n)
    if (K is None) != (U is None):
        raise InputError("K" if K is None else "U", None, "K and U must be given together")
    margins = tightening_margins(X.A, A_K, W, N)
    states = [Polytope(X.A, X.b - m) for m in margins]
    inputs = None
    if K is not None and U is not None:
        if not isinstance(U, Polytope):
            raise InputError("U", U, "must be a Polytope")
        K = require_finite("K", K)
        if K.shape != (U.dim, n):
            raise InputError("K", K, f"must have shape ({U.dim}, {n})")
        margins_u = tightening_margins(U.A @ K, A_K, W, N)
        inputs = [Polytope(U.A, U.b - m) for m in margins_u]
    if check_empty:
        i = _first_empty(states)
        if i is not None:
            raise EmptySetError("tightened state set X ⊖ H(i)", i)
        i = _first_empty(inputs or [])
        if i is not None:
            raise EmptySetError("tightened input set U ⊖ K H(i)", i)
    return TightenedSets(states, inputs)


def _first_empty(sets: list[Polytope]) -> int | None:
    """Index of the first empty polytope of ``sets`` (all with the rows of the first: only the
    right-hand sides differ), by one warm-started model (:class:`SupportLp`) whose right-hand
    sides change; a set the model cannot settle (an empty one among them) by its own LP."""
    lp = SupportLp.create(sets[0].A, sets[0].b) if sets else None
    for i, P in enumerate(sets):
        feasible = None
        if lp is not None and np.array_equal(P.A, sets[0].A):
            lp.set_all_rhs(P.b)
            feasible = lp.feasible()
        if not feasible and P.is_empty():
            return i
    return None


def is_invariant(
    P: Polytope, A_cl: ArrayLike, W: ConvexSet | None = None, tol: float = 1e-7
) -> bool:
    """True if A_cl P ⊕ W ⊆ P (robust positive invariance; W = None means W = {0}).

    Row-wise support test h_P(A_cl^T a_i) + h_W(a_i) <= b_i + tol ||a_i||, each h_P by LP.
    The default ``tol`` leaves room for the LP accuracy (HiGHS, ~1e-9 on well-scaled data).
    """
    if not isinstance(P, Polytope):
        raise InputError("P", P, "must be a Polytope")
    n = P.dim
    A_cl = _square("A_cl", A_cl, n)
    if P.n_constraints == 0:
        return True
    h = P.support_many(P.A @ A_cl)
    if np.all(np.isneginf(h)):
        return True  # the empty set is invariant
    if W is not None:
        _check_dim("W", W, n)
        h = h + support_values(W, P.A)
    return bool(np.all(h <= P.b + tol * np.linalg.norm(P.A, axis=1)))


def _bounding_box(P: Polytope, lp: SupportLp | None) -> Box | None:
    """Bounding box of the non-empty ``P`` from its support LPs along ±e_i (the model's,
    else :meth:`Polytope.bounding_box`); ``None`` if P is unbounded."""
    n = P.dim
    eye = np.eye(n)
    if lp is not None:
        hi = [lp.support(eye[i]) for i in range(n)]
        lo = [lp.support(-eye[i]) for i in range(n)]
        if all(v is not None for v in hi + lo):
            hi_a, lo_a = np.array(hi), -np.array(lo)
            return Box(lo_a, np.maximum(hi_a, lo_a))
    try:
        return P.bounding_box()
    except UnboundedSetError:
        return None


def max_positive_invariant(
    A_cl: ArrayLike,
    constraints: Polytope,
    W: ConvexSet | None = None,
    *,
    terminal: Polytope | None = None,
    lambda_scale: float | None = None,
    max_iter: int = 500,
    tol: float = 1e-9,
    reduce: bool = True,
    return_steps: bool = False,
) -> Polytope | tuple[Polytope, int]:
    """Maximal (robust) positive invariant set of x+ = A_cl x + w, w in W, inside the constraints.

    O_inf = {x : A_cl^k x in C ⊖ ⊕_{j<k} A_cl^j W for all k >= 0}, where C = ``constraints``
    ∩ {x : A_T x <= lambda_scale * b_T} with (A_T, b_T) = ``terminal`` (optional).

    Lifted use (MPC for tracking, Urrios et al. 2024 eqs. 73-76; Limon et al. 2008): pass the
    lifted A_cl = [[A + B K_t, B L], [0, I]], the constraints (73)-(74) as ``constraints`` in
    (x, theta) space, the admissible-reference rows (75) as ``terminal`` with
    ``lambda_scale`` = lambda_t < 1 (without it the eigenvalues 1 of the theta block make the set
    not finitely determined), and W = LinearMap(E, L(N)) with E = [I; 0] embedding the
    disturbance into the lifted space. Rows of C are tightened exactly like the other rows.

    Gilbert & Tan 1991 (Alg. 3.2) / Kolmanovsky & Gilbert 1998 (Thm 4.1): step k adds the rows
    F A_cl^k x <= g - h_{H(k)}(F^T) that are not redundant for the current set (one LP each, after
    cheap duplicate and bounding-box screens); it stops at the first step where all are redundant
    (a row counts as redundant if it is violated by at most ``tol`` in normalized units, so the
    result is invariant up to about ``tol * ||A_cl||`` plus the LP accuracy; it passes
    :func:`is_invariant` with its default tolerance).

    Raises :class:`EmptySetError` (with the step) if the set becomes empty and
    :class:`NotFinitelyDeterminedError` if ``max_iter`` steps do not suffice. With ``reduce`` the
    result has its redundant rows removed; ``return_steps`` also returns the determinedness index.
    """
    if not isinstance(constraints, Polytope):
        raise InputError("constraints", constraints, "must be a Polytope")
    n = constraints.dim
    A_cl = _square("A_cl", A_cl, n)
    if W is not None:
        _check_dim("W", W, n)
    if int(max_iter) != max_iter or max_iter < 1:
        raise InputError("max_iter", max_iter, "must be an integer >= 1")
    F, g = constraints.A, constraints.b
    if terminal is not None:
        if not isinstance(terminal, Polytope) or terminal.dim != n:
            raise InputError("terminal", terminal, f"must be a Polytope of dimension {n}")
        lam = 1.0 if lambda_scale is None else require_positive("lambda_scale", lambda_scale)
        F = np.vstack([F, terminal.A])
        g = np.concatenate([g, lam * terminal.b])
    elif lambda_scale is not None:
        raise InputError("lambda_scale", lambda_scale, "needs a `terminal` polytope to scale")
    if F.shape[0] == 0:
        raise UnboundedSetError("constraints", None, "no constraint rows")

    name = "maximal " + ("" if W is None else "robust ") + "positive invariant set"
    P = Polytope(F, g).remove_redundant(tol=tol)
    if not lp_feasible(P.A, P.b)[0]:
        raise EmptySetError(name, 0, "the constraint set itself is empty")
    # every support LP of the iteration on one warm-started model of the current set
    lp = SupportLp.create(P.A, P.b)
    box = _bounding_box(P, lp)

    An, bn = P.A, P.b  # current set, unit rows
    Fk = np.array(F, dtype=float)  # rows of F A_cl^k
    margin = np.zeros(F.shape[0])  # h_{H(k)} along the rows of F
    for k in range(1, int(max_iter) + 1):
        if W is not None:
            margin = margin + support_values(W, Fk)  # adds h_W((A_cl^{k-1})^T f)
        Fk = Fk @ A_cl
        rhs = g - margin
        nrm = np.linalg.norm(Fk, axis=1)
        small = nrm <= 1e-14 * max(1.0, float(np.max(np.abs(F))))
        if np.any(rhs[small] < -tol):
            raise EmptySetError(name, k, "a constraint row became 0 <= negative")
        cand = np.flatnonzero(~small)
        Fn = Fk[cand] / nrm[cand, None]
        rn = rhs[cand] / nrm[cand]
        redundant = np.zeros(cand.size, dtype=bool)
        # screen 1: a row already present with (nearly) the same normal a: for x in the box,
        # f^T x <= a^T x + h_box(f - a) <= b_a + h_box(f - a), so the row is implied if that
        # bound is <= its rhs (without a box only exact duplicates count)
        if An.shape[0]:
            for j, i_near in zip(*np.nonzero((Fn @ An.T) >= 1.0 - 1e-6)):
                if redundant[j]:
                    continue
                diff = Fn[j] - An[i_near]
                if box is not None:
                    slack = box.support(diff)[0]
                else:
                    slack = np.inf if np.any(diff) else 0.0
                redundant[j] = bn[i_near] + slack <= rn[j] + tol
        # screen 2: the bounding box of O_0 (an outer bound of every O_k) satisfies the row
        if box is not None:
            redundant |= box.support_many(Fn) <= rn + tol
        new_rows: list[int] = []
        for j in np.flatnonzero(~redundant):
            value = None if lp is None else lp.support(Fn[j])
            if value is None:  # not settled by the model (unbounded, infeasible): one LP
                status, value, _ = lp_max(Fn[j], An, bn)
                if status == INFEASIBLE:
                    raise EmptySetError(name, k)
            if value > rn[j] + tol:  # includes +inf (current set unbounded along the row)
                new_rows.append(j)
        if not new_rows:
            out = Polytope(An, bn)
            if reduce:
                out = out.remove_redundant(tol=tol)
            return (out, k - 1) if return_steps else out
        An = np.vstack([An, Fn[new_rows]])
        bn = np.concatenate([bn, rn[new_rows]])
        feasible = None
        if lp is not None:
            lp.add_rows(Fn[new_rows], rn[new_rows])
            feasible = lp.feasible()
        if not (feasible or lp_feasible(An, bn)[0]):
            raise EmptySetError(name, k)
    raise NotFinitelyDeterminedError(
        name,
        int(max_iter),
        An.shape[0],
        "check that A_cl is Schur stable on the constrained subspace, that the constraints are "
        "bounded, and (lifted tracking sets) that lambda_scale < 1",
    )
