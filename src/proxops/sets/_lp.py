"""LPs of the set computations: ``scipy.optimize.linprog(method="highs")`` and a reusable model.

All LPs here have free variables (linprog's default bound is x >= 0, which would silently restrict
every set to the positive orthant) and are posed as maximizations ``max c^T x s.t. A x <= b``.

:class:`SupportLp` answers many such LPs on one polyhedron (new objectives, changed right-hand
sides, added or dropped rows) with one HiGHS model through its dual, re-solved from the
previous basis; a query it cannot settle (not optimal) is left to :func:`lp_max`.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

__all__ = ["INFEASIBLE", "OPTIMAL", "UNBOUNDED", "LPFailure", "SupportLp", "lp_feasible",
           "lp_max"]

OPTIMAL, INFEASIBLE, UNBOUNDED = 0, 2, 3


class LPFailure(RuntimeError):
    """HiGHS returned neither an optimum nor a certificate (iteration limit, numerics)."""


def _linprog(c, A, b, bounds):
    # HiGHS tolerances are absolute (1e-7 on primal and dual feasibility): scale the rows and the
    # objective to unit norm so that tiny directions or rows are not lost in the tolerance.
    nrm = np.linalg.norm(A, axis=1)
    s = np.where(nrm > 0.0, nrm, 1.0)
    cn = float(np.linalg.norm(c))
    res = linprog(
        -c / (cn if cn > 0.0 else 1.0),
        A_ub=A / s[:, None],
        b_ub=b / s,
        bounds=bounds,
        method="highs",
    )
    if res.status == 0 and cn > 0.0:
        res.fun = res.fun * cn
    return res


def lp_feasible(A: np.ndarray, b: np.ndarray) -> tuple[bool, np.ndarray | None]:
    """Return (feasible, a feasible point) for ``A x <= b``."""
    n = A.shape[1]
    if A.shape[0] == 0:
        return True, np.zeros(n)
    res = _linprog(np.zeros(n), A, b, (None, None))
    if res.status == 0:
        return True, np.asarray(res.x, dtype=float)
    if res.status == 2:
        return False, None
    raise LPFailure(f"feasibility LP failed: {res.message}")


def lp_max(
    c: np.ndarray, A: np.ndarray, b: np.ndarray, bounds=(None, None)
) -> tuple[int, float, np.ndarray | None]:
    """Solve ``max c^T x s.t. A x <= b``; return (status, value, maximizer).

    status is OPTIMAL (value finite), INFEASIBLE (value -inf) or UNBOUNDED (value +inf); the
    maximizer is ``None`` unless the status is OPTIMAL.
    """
    n = A.shape[1]
    if A.shape[0] == 0 and bounds == (None, None):
        if np.any(c != 0.0):
            return UNBOUNDED, np.inf, None
        return OPTIMAL, 0.0, np.zeros(n)
    res = _linprog(c, A, b, bounds)
    if res.status == 0:
        return OPTIMAL, float(-res.fun), np.asarray(res.x, dtype=float)
    if res.status in (2, 4):
        # HiGHS may answer "unbounded or infeasible" (scipy status 4) or report infeasibility
        # from presolve: settle it with a pure feasibility problem.
        res0 = _linprog(np.zeros_like(c), A, b, bounds)
        if res0.status == 2:
            return INFEASIBLE, -np.inf, None
        if res0.status == 0 and res.status == 4:
            return UNBOUNDED, np.inf, None
        if res0.status == 0 and res.status == 2:
            raise LPFailure(f"inconsistent LP status: {res.message}")
        raise LPFailure(f"LP failed: {res.message}")
    if res.status == 3:
        return UNBOUNDED, np.inf, None
    raise LPFailure(f"LP failed: {res.message}")


class SupportLp:
    """Support values ``h(c) = max c^T x s.t. A x <= b`` of one polyhedron, many times over.

    Each query solves the LP dual (strong duality: equal optimal values)

        h(c) = min_y b^T y   s.t.   A^T y = c,   y >= 0,

    on one HiGHS model: columns y_r (one per row of A, cost b_r), rows the n equalities. A new
    direction changes only the equalities' right-hand side, a changed ``b_r`` one cost, a row
    added is a column added, a row dropped a column fixed at 0; every solve starts from the
    previous optimal basis. With rows >> n (a 39-D polytope of ~300 rows) the simplex basis is
    n x n instead of the primal's rows x rows: ~2.5 x less CPU per LP than the primal model.
    ``y = 0`` is feasible for ``c = 0``, so ``h(0) = 0`` (optimal) iff ``A x <= b`` is
    feasible (Farkas): :meth:`feasible`.

    A query returns ``None`` when the dual did not end optimal (an unbounded or infeasible
    primal, or a numerical failure): the caller settles it with :func:`lp_max` (whose statuses
    are the reference). :meth:`create` returns ``None`` without ``highspy``. Rows are used as
    given (callers pass unit rows, as :func:`_linprog` would make them).
    """

    def __init__(self, A: np.ndarray, b: np.ndarray, highspy) -> None:
        self._hs = highspy
        self._inf = highspy.kHighsInf
        n = A.shape[1]
        self.n, self.m = int(n), 0
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        # the n equality rows A^T y = c, empty until columns are added (c = 0 for now)
        h.addRows(n, np.zeros(n), np.zeros(n), 0, np.zeros(n, dtype=np.int32),
                  np.zeros(0, dtype=np.int32), np.zeros(0))
        self._h = h
        self._rows = np.arange(n, dtype=np.int32)
        self.add_rows(A, b)

    @classmethod
    def create(cls, A: np.ndarray, b: np.ndarray) -> SupportLp | None:
        """A model of ``A x <= b`` (A of shape (m, n)), or ``None`` if highspy is missing."""
        try:
            import highspy
        except ImportError:  # pragma: no cover - highspy ships with cvxpy / scipy users
            return None
        return cls(np.asarray(A, dtype=float), np.asarray(b, dtype=float), highspy)

    def add_rows(self, A: np.ndarray, b: np.ndarray) -> None:
        """Append rows ``A x <= b`` (columns y_r >= 0 with cost b_r of the dual)."""
        A = np.ascontiguousarray(A, dtype=float)
        k, n = A.shape
        if k == 0:
            return
        # column r holds row r of A: the dual's column-wise matrix is A's rows back to back
        self._h.addCols(k, np.ascontiguousarray(b, dtype=float), np.zeros(k),
                        np.full(k, self._inf), k * n, np.arange(0, k * n, n, dtype=np.int32),
                        np.tile(self._rows, k), A.ravel())
        self.m += k

    def set_rhs(self, i: int, value: float) -> None:
        """Change the right-hand side ``b_i`` of row i (the dual cost of y_i)."""
        self._h.changeColCost(int(i), float(value))

    def set_all_rhs(self, b: np.ndarray) -> None:
        """Change every right-hand side at once."""
        self._h.changeColsCost(self.m, np.arange(self.m, dtype=np.int32),
                               np.ascontiguousarray(b, dtype=float))

    def drop_row(self, i: int) -> None:
        """Remove row i from the polyhedron (its dual variable fixed at 0)."""
        self._h.changeColBounds(int(i), 0.0, 0.0)

    def support(self, c: np.ndarray) -> float | None:
        """``h(c)`` if the dual ends optimal (the primal then has a finite optimum), else None."""
        c = np.ascontiguousarray(c, dtype=float)
        self._h.changeRowsBounds(self.n, self._rows, c, c)
        self._h.run()
        if self._h.getModelStatus() != self._hs.HighsModelStatus.kOptimal:
            return None
        return float(self._h.getInfo().objective_function_value)

    def feasible(self) -> bool | None:
        """True if ``A x <= b`` has a point (``h(0) = 0``), None if the model cannot tell."""
        return None if self.support(np.zeros(self.n)) is None else True
