"""Polytopes in H-representation P = {x in R^n : A x <= b}.

Design rule for this package: never enumerate vertices (in 6-D that is combinatorial and
numerically fragile). Every operation below is either exact row arithmetic on (A, b) or one LP per
row/direction (``scipy.optimize.linprog(method="highs")``):

* Pontryagin difference P ⊖ S = {x : A x <= b - h_S(A^T)} is exact for any set S with a support
  function (Kolmanovsky & Gilbert 1998, Thm 2.3).
* Containment S ⊆ P iff h_S(a_i) <= b_i for every row (support-function test).
* Minkowski sum P ⊕ S is *not* exact in H-representation in general: {x : A x <= b + h_S(A^T)} is
  the tightest outer approximation with P's facet normals, and it is exact when those normals are
  all the facet normals of P ⊕ S (e.g. box ⊕ box, or S a point). Extra directions can be added.
  For containment tests prefer the lazy :class:`~proxops.sets.support.MinkowskiSum`.

Tolerances: ``tol`` arguments are distances, i.e. a row a^T x <= b is tested as
a^T x - b <= tol * ||a||, so results do not depend on the row scaling. Tests that rest on LP
values (``contains_set``, ``subset_of``) default to 1e-7 to absorb the LP accuracy; pure point
tests (``contains``) default to 1e-9. Work in units where the set has size O(1) (the paper uses
metres and minutes for this reason).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from proxops.sets._lp import INFEASIBLE, OPTIMAL, UNBOUNDED, SupportLp, lp_feasible, lp_max
from proxops.sets.box import Box
from proxops.sets.errors import EmptySetError, UnboundedSetError
from proxops.sets.support import ConvexSet, as_direction, as_directions, support_values
from proxops.validation import InputError, require_finite, require_positive

__all__ = ["Polytope"]


def _drop_redundant_rows(A: np.ndarray, b: np.ndarray, tol: float
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Rows of a non-empty ``{A x <= b}`` (unit rows, no duplicates) that are not redundant.

    Row i is redundant if ``max a_i^T x`` s.t. the other kept rows and ``a_i^T x <= b_i + 1``
    is ``<= b_i + tol``; rows are visited in order and a redundant row leaves the model. All
    these LPs share one :class:`~proxops.sets._lp.SupportLp` (the LP dual on one HiGHS model,
    rows already unit-norm as in :mod:`proxops.sets._lp`): visiting row i only changes the
    direction to ``a_i`` and row i's right-hand side, so each solve starts from the previous
    optimal basis instead of a new ``linprog`` call. A row whose LP does not end optimal is
    settled by :func:`~proxops.sets._lp.lp_max`, as is every row if ``highspy`` is not
    importable.
    """
    m = A.shape[0]
    keep = np.ones(m, dtype=bool)
    lp = SupportLp.create(A, b)
    for i in range(m):
        keep[i] = False
        value = None
        if lp is not None:
            lp.set_rhs(i, float(b[i]) + 1.0)  # row i relaxed by 1 keeps the LP bounded
            value = lp.support(A[i])
        if value is None:  # no warm-started optimum: the stand-alone LP decides
            Ai = np.vstack([A[keep], A[i]])
            bi = np.concatenate([b[keep], [b[i] + 1.0]])
            status, value, _ = lp_max(A[i], Ai, bi)
            keep[i] = not (status == OPTIMAL and value <= b[i] + tol)
        else:
            keep[i] = not value <= b[i] + tol
        if lp is not None:  # a kept row is restored, a redundant one leaves the model
            if keep[i]:
                lp.set_rhs(i, float(b[i]))
            else:
                lp.drop_row(i)
    return A[keep], b[keep]


class Polytope:
    """The polyhedron {x : A x <= b}; A has shape (m, n), b shape (m,).

    m = 0 is allowed (the whole space). The set may be empty or unbounded: use
    :meth:`is_empty` and :meth:`is_bounded` to find out.
    """

    __slots__ = ("_A", "_b")

    def __init__(self, A: ArrayLike, b: ArrayLike) -> None:
        A = require_finite("A", A)
        b = require_finite("b", b)
        if A.ndim != 2 or A.shape[1] < 1:
            raise InputError("A", A, "must be a 2-D array of shape (m, n) with n >= 1")
        m = A.shape[0]
        if b.ndim == 2 and b.shape[1] == 1:
            b = b[:, 0]
        if b.ndim == 0 and m == 1:
            b = b.reshape(1)
        if b.shape != (m,):
            raise InputError("b", b, f"must have shape ({m},) to match A of shape {A.shape}")
        A = np.array(A, dtype=float)
        b = np.array(b, dtype=float)
        A.flags.writeable = False
        b.flags.writeable = False
        self._A, self._b = A, b

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_box(cls, lo: ArrayLike | Box, hi: ArrayLike | None = None) -> Polytope:
        """{x : lo <= x <= hi} as 2n rows [I; -I] x <= [hi; -lo]."""
        box = lo if isinstance(lo, Box) else Box(lo, hi)  # type: ignore[arg-type]
        n = box.dim
        eye = np.eye(n)
        return cls(np.vstack([eye, -eye]), np.concatenate([box.hi, -box.lo]))

    @classmethod
    def empty(cls, n: int) -> Polytope:
        """A canonical empty polytope in R^n (x_1 <= -1 and -x_1 <= -1)."""
        A = np.zeros((2, int(n)))
        A[0, 0], A[1, 0] = 1.0, -1.0
        return cls(A, np.array([-1.0, -1.0]))

    # ------------------------------------------------------------------ basic properties
    @property
    def dim(self) -> int:
        return int(self._A.shape[1])

    @property
    def n_constraints(self) -> int:
        return int(self._A.shape[0])

    @property
    def A(self) -> np.ndarray:
        return self._A

    @property
    def b(self) -> np.ndarray:
        return self._b

    def _row_norms(self) -> np.ndarray:
        return np.linalg.norm(self._A, axis=1)

    def __repr__(self) -> str:
        return f"Polytope(dim={self.dim}, n_constraints={self.n_constraints})"

    # ------------------------------------------------------------------ membership
    def contains(self, x: ArrayLike, tol: float = 1e-9) -> bool | np.ndarray:
        """Membership of one point (n,) -> bool, or of a batch (k, n) -> bool array.

        Row i passes if a_i^T x - b_i <= tol * ||a_i||.
        """
        x = require_finite("x", x)
        if x.shape[-1:] != (self.dim,) or x.ndim > 2:
            raise InputError("x", x, f"must have shape ({self.dim},) or (k, {self.dim})")
        viol = np.atleast_2d(x) @ self._A.T - self._b
        ok = np.all(viol <= tol * self._row_norms(), axis=1)
        return bool(ok[0]) if x.ndim == 1 else ok

    # ------------------------------------------------------------------ LP queries
    def support(self, d: ArrayLike) -> tuple[float, np.ndarray | None]:
        """(h_P(d), maximizer) by LP; (+inf, None) if unbounded, (-inf, None) if empty."""
        d = as_direction(d, self.dim)
        _, value, x = lp_max(d, self._A, self._b)
        return value, x

    def support_many(self, D: ArrayLike) -> np.ndarray:
        """h_P on every row of D (one LP per row)."""
        D = as_directions(D, self.dim)
        return np.array([lp_max(d, self._A, self._b)[1] for d in D], dtype=float)

    def is_empty(self) -> bool:
        """True if no x satisfies A x <= b (one feasibility LP)."""
        return not lp_feasible(self._A, self._b)[0]

    def chebyshev_center(self) -> tuple[np.ndarray, float]:
        """Center and radius of the largest inscribed ball (one LP).

        max r s.t. a_i^T x + ||a_i|| r <= b_i, r >= 0. A radius of 0 means the set is not
        full-dimensional; +inf means it contains arbitrarily large balls (the returned center is
        then an interior point with a ball of radius >= 1). Raises :class:`EmptySetError` if empty.
        """
        n = self.dim
        Aa = np.hstack([self._A, self._row_norms()[:, None]])
        c = np.zeros(n + 1)
        c[-1] = 1.0
        bounds = [(None, None)] * n + [(0.0, None)]
        status, value, z = lp_max(c, Aa, self._b, bounds=bounds)
        if status == INFEASIBLE:
            raise EmptySetError("polytope", None, "no Chebyshev center")
        if status == UNBOUNDED:
            bounds[-1] = (0.0, 1.0)
            status, _, z = lp_max(c, Aa, self._b, bounds=bounds)
            assert status == OPTIMAL and z is not None
            return z[:n], np.inf
        assert z is not None
        return z[:n], float(value)

    def interior_point(self) -> np.ndarray:
        """A point of P as deep inside as possible (the Chebyshev center)."""
        return self.chebyshev_center()[0]

    def bounding_box(self) -> Box:
        """Smallest enclosing axis-aligned box (2n LPs).

        Raises :class:`EmptySetError` if P is empty and :class:`UnboundedSetError` if unbounded.
        """
        n = self.dim
        eye = np.eye(n)
        hi = self.support_many(eye)
        lo = -self.support_many(-eye)
        if np.any(np.isneginf(hi)):
            raise EmptySetError("polytope", None, "no bounding box")
        if not (np.all(np.isfinite(hi)) and np.all(np.isfinite(lo))):
            bad = np.flatnonzero(~(np.isfinite(hi) & np.isfinite(lo)))
            raise UnboundedSetError("polytope", bad.tolist(), "along these coordinate axes")
        return Box(lo, np.maximum(hi, lo))

    def is_bounded(self) -> bool:
        """True if P is bounded (support finite along ±e_i; an empty set counts as bounded)."""
        try:
            self.bounding_box()
        except UnboundedSetError:
            return False
        except EmptySetError:
            return True
        return True

    # ------------------------------------------------------------------ row arithmetic
    def normalize(self) -> Polytope:
        """Rows scaled to unit Euclidean norm (zero rows are kept unchanged)."""
        nrm = self._row_norms()
        s = np.where(nrm > 0.0, nrm, 1.0)
        return Polytope(self._A / s[:, None], self._b / s)

    def scale(self, lam: float) -> Polytope:
        """lam P = {lam y : y in P} = {x : A x <= lam b} for lam > 0 (scaling about the origin)."""
        lam = require_positive("lam", lam)
        return Polytope(self._A, lam * self._b)

    def translate(self, t: ArrayLike) -> Polytope:
        """P + t = {x : A x <= b + A t}."""
        t = as_direction(t, self.dim, "t")
        return Polytope(self._A, self._b + self._A @ t)

    def intersect(self, other: Polytope) -> Polytope:
        """P ∩ other (stack the rows; no redundancy removal)."""
        if not isinstance(other, Polytope):
            raise InputError("other", other, "must be a Polytope")
        if other.dim != self.dim:
            raise InputError("other.dim", other.dim, f"must equal {self.dim}")
        return Polytope(np.vstack([self._A, other.A]), np.concatenate([self._b, other.b]))

    def preimage(self, M: ArrayLike) -> Polytope:
        """{x in R^k : M x in P} = {x : (A M) x <= b} for any M of shape (n, k) (exact)."""
        M = require_finite("M", M)
        if M.ndim != 2 or M.shape[0] != self.dim:
            raise InputError("M", M, f"must have shape ({self.dim}, k)")
        return Polytope(self._A @ M, self._b)

    def linear_map(self, M: ArrayLike) -> Polytope:
        """M P = {M x : x in P} = {y : A M^{-1} y <= b} for invertible square M (exact).

        For a singular or non-square M the image needs a projection, which this package does not
        do in H-representation; use the lazy ``LinearMap(M, P)`` for its support function.
        """
        M = require_finite("M", M)
        n = self.dim
        if M.shape != (n, n):
            raise InputError("M", M, f"must be square ({n}, {n}); use LinearMap for other shapes")
        if not np.isfinite(np.linalg.cond(M)) or np.linalg.cond(M) > 1e12:
            raise InputError("M", M, "must be invertible (use preimage or LinearMap otherwise)")
        # A M^{-1} = (M^{-T} A^T)^T
        return Polytope(np.linalg.solve(M.T, self._A.T).T, self._b)

    # ------------------------------------------------------------------ set algebra
    def minus(self, S: ConvexSet) -> Polytope:
        """Pontryagin difference P ⊖ S = {x : x + s in P for all s in S} (exact).

        Row-wise b_i - h_S(a_i) (Kolmanovsky & Gilbert 1998, Thm 2.3). If S is unbounded along
        some a_i the result is empty (returned as :meth:`Polytope.empty`).
        """
        if getattr(S, "dim", None) != self.dim:
            raise InputError("S.dim", getattr(S, "dim", None), f"must equal {self.dim}")
        h = support_values(S, self._A)
        if np.any(np.isneginf(h)):
            raise InputError("S", S, "must be non-empty for a Pontryagin difference")
        if np.any(np.isposinf(h)):
            return Polytope.empty(self.dim)
        return Polytope(self._A, self._b - h)

    def minkowski_sum(self, S: ConvexSet, directions: ArrayLike | None = None) -> Polytope:
        """Outer approximation of P ⊕ S with P's facet normals (plus optional extra directions).

        {x : a_i^T x <= b_i + h_S(a_i)} ∩ {x : d_k^T x <= h_P(d_k) + h_S(d_k)}. It equals P ⊕ S
        exactly iff the chosen normals include every facet normal of P ⊕ S (e.g. both are
        axis-aligned boxes). Rows along which S is unbounded are dropped.
        """
        if getattr(S, "dim", None) != self.dim:
            raise InputError("S.dim", getattr(S, "dim", None), f"must equal {self.dim}")
        A, b = self._A, self._b + support_values(S, self._A)
        if directions is not None:
            D = as_directions(directions, self.dim, "directions")
            A = np.vstack([A, D])
            b = np.concatenate([b, self.support_many(D) + support_values(S, D)])
        keep = np.isfinite(b)
        if np.any(np.isneginf(b)):
            return Polytope.empty(self.dim)
        return Polytope(A[keep], b[keep])

    def contains_set(self, S: ConvexSet, tol: float = 1e-7) -> bool:
        """S ⊆ P iff h_S(a_i) <= b_i + tol ||a_i|| for every row (an empty S is contained)."""
        if getattr(S, "dim", None) != self.dim:
            raise InputError("S.dim", getattr(S, "dim", None), f"must equal {self.dim}")
        if self.n_constraints == 0:
            return True
        h = support_values(S, self._A)
        if np.all(np.isneginf(h)):
            return True
        return bool(np.all(h <= self._b + tol * self._row_norms()))

    def subset_of(self, other: Polytope, tol: float = 1e-7) -> bool:
        """P ⊆ other (one LP per row of ``other``)."""
        if not isinstance(other, Polytope):
            raise InputError("other", other, "must be a Polytope")
        return other.contains_set(self, tol)

    # ------------------------------------------------------------------ redundancy
    def remove_redundant(self, tol: float = 1e-9) -> Polytope:
        """An equivalent polytope without redundant rows (rows are normalized).

        Zero rows and duplicated rows are dropped first; then row i is redundant if
        max a_i^T x s.t. (other kept rows, a_i^T x <= b_i + 1) <= b_i + tol (one LP per row; the
        relaxed copy of row i keeps the LP bounded). The row LPs are one HiGHS model of their
        dual re-solved from the previous basis (:func:`_drop_redundant_rows`), ~12 x faster
        than one ``linprog`` per row with the same verdicts. An empty polytope is returned as
        :meth:`Polytope.empty`.
        """
        P = self.normalize()
        A, b = P.A, P.b
        nrm = P._row_norms()
        zero = nrm == 0.0
        if np.any(b[zero] < -tol):
            return Polytope.empty(self.dim)
        A, b = A[~zero], b[~zero]
        if A.shape[0] == 0:
            return Polytope(A, b)
        # duplicates: identical normalized rows, keep the smallest rhs
        key = np.round(A, 12)
        order = np.lexsort(np.vstack([b, key.T[::-1]]))  # primary: row, then rhs
        A, b, key = A[order], b[order], key[order]
        first = np.ones(A.shape[0], dtype=bool)
        first[1:] = np.any(key[1:] != key[:-1], axis=1)
        A, b = A[first], b[first]
        if not lp_feasible(A, b)[0]:
            return Polytope.empty(self.dim)
        return Polytope(*_drop_redundant_rows(A, b, tol))
