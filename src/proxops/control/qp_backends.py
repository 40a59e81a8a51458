"""Parametric QP backends for condensed MPC problems (set up once, update vectors per step).

Every backend solves

    min_z  1/2 z'H z + f'z   s.t.   lb <= z[:n_b] <= ub   (simple bounds, fixed),
                                    lower <= C z <= upper  (general rows, per-step bounds)

where H, C, lb, ub are fixed at construction and (f, lower, upper) change at each call
(``lower`` may hold -inf). This is the structure of the condensed MPC for tracking of
:mod:`proxops.control.mpc_tracking`: only F x and w + E x depend on the state.

* :class:`DaqpBackend` (default) -- DAQP dense dual active set (Arnström et al. 2022) through
  its reusable ``daqp.Model`` workspace: H is factorized once in ``setup``; each step calls
  ``update(f, bupper, blower)`` and ``solve()``. The working set of the previous solve is kept,
  which warm-starts closed-loop use (consecutive states have similar active sets).
* :class:`OsqpBackend` -- OSQP (ADMM) with ``setup`` once, ``update(q, l, u)`` and warm start.
  Polishing is off by default: OSQP 1.x prints "Polishing not needed ..." to stdout on every
  solve without active constraints, even with ``verbose=False`` (osqp/osqp issue #785), which
  would corrupt JSON output; tight ``eps`` (1e-9) gives the accuracy instead.
* :class:`ClarabelBackend` -- Clarabel interior point with ``update(q, b)`` (data updates
  need presolve off; the cone structure is fixed).

Each ``solve`` returns a :class:`BackendResult`; a backend never raises on a failed solve.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from proxops.validation import InputError

__all__ = [
    "BACKENDS",
    "BackendResult",
    "ClarabelBackend",
    "DaqpBackend",
    "OsqpBackend",
    "make_backend",
]

_INF = 1e30  # DAQP's infinity (DAQP_INF); OSQP also treats |bounds| >= 1e30 as infinite


@dataclass(frozen=True)
class BackendResult:
    """Outcome of one QP solve: ``z`` is ``None`` unless ``ok``; times in seconds."""

    z: np.ndarray | None
    ok: bool
    status: str
    iterations: int
    solve_time: float


class DaqpBackend:
    """DAQP through ``daqp.Model`` (one workspace, updated in place each step)."""

    name = "daqp"
    _FLAGS: ClassVar[dict[int, str]] = {  # DAQP exit flags (https://darnstrom.github.io/daqp/parameters)
        1: "optimal", 2: "soft_optimal", 4: "optimal_inexact", -1: "infeasible", -2: "cycling",
        -3: "unbounded", -4: "iteration_limit", -5: "nonconvex",
        -6: "overdetermined_initial_set", -7: "time_limit", -8: "unsupported",
    }
    """Flag 4 (``DAQP_EXIT_OPTIMAL_INEXACT``, DAQP >= 0.10; not in the documentation's table):
    the active-set iteration cycled, DAQP then only added constraints violated above the
    rounding level of its iterate (its "noise floor"), and the optimal point it returns still
    violates a hard constraint by more than ``primal_tol``. DAQP counts it as a success
    (``> 0``), and so does :meth:`solve` (``ok``), but it records the point's largest
    violation of the bounds and rows in :attr:`last_violation` so that a caller can judge it
    (the NRHO programs reject a point violating their rows by more than 1e-6 relative)."""

    def __init__(self, H: np.ndarray, C: np.ndarray, lb: np.ndarray, ub: np.ndarray, *,
                 primal_tol: float = 1e-8, iter_limit: int = 1000) -> None:
        import daqp

        self._H = np.ascontiguousarray(H, dtype=float)
        self._C = np.ascontiguousarray(C, dtype=float)
        nb = lb.size
        self._nb = nb
        m = nb + self._C.shape[0]
        self._bu = np.empty(m)
        self._bl = np.empty(m)
        self._bu[:nb] = np.minimum(ub, _INF)
        self._bl[:nb] = np.maximum(lb, -_INF)
        self._bu[nb:] = _INF
        self._bl[nb:] = -_INF
        self._settings = {"primal_tol": primal_tol, "iter_limit": iter_limit}
        self._daqp = daqp
        self._lam: np.ndarray | None = None  # the last successful solve's multipliers
        self.last_violation = 0.0
        self._setup(np.zeros(self._H.shape[0]))

    def _setup(self, f):
        self._model = self._daqp.Model()
        self._model.settings = self._settings
        flag, _ = self._model.setup(self._H, f, self._C, self._bu, self._bl)
        if flag < 0:
            raise InputError("H", self._H, f"DAQP setup failed (exit flag {flag})")

    ACTIVE, LOWER = 1, 2  # DAQP's constraint-state bits (daqp/include/constants.h)

    @property
    def last_sense(self) -> np.ndarray | None:
        """The optimal working set of the last solve, from its multipliers' signs (one int
        per bound then row, as ``sense`` of :meth:`solve`); ``None`` after a failed solve.
        Formed when read (a closed loop that does not warm-start from it pays nothing)."""
        lam = self._lam
        if lam is None:
            return None
        st = np.zeros(lam.size, dtype=np.intc)
        st[lam > 0] = self.ACTIVE
        st[lam < 0] = self.ACTIVE | self.LOWER
        return st

    def solve(self, f: np.ndarray, lower: np.ndarray, upper: np.ndarray,
              sense: np.ndarray | None = None) -> BackendResult:
        """Solve with the new vectors. ``sense`` (optional, one int per bound then row:
        :attr:`ACTIVE`, ``ACTIVE | LOWER`` or 0) is the working set to start from; without
        it the previous solve's working set is kept. After a successful solve
        :attr:`last_sense` holds the optimal working set (from the multipliers' signs), and
        :attr:`last_violation` the point's largest constraint violation if DAQP returned flag
        4 (``optimal_inexact``; 0 otherwise)."""
        nb = self._nb
        np.minimum(upper, _INF, out=self._bu[nb:])
        np.maximum(lower, -_INF, out=self._bl[nb:])
        t0 = time.perf_counter()
        if sense is None:
            self._model.update(f=f, bupper=self._bu, blower=self._bl)
        else:
            self._model.update(f=f, bupper=self._bu, blower=self._bl,
                               sense=np.ascontiguousarray(sense, dtype=np.intc))
        z, _, flag, info = self._model.solve()
        dt = time.perf_counter() - t0
        ok = flag > 0
        self._lam = None
        self.last_violation = 0.0
        if flag == 4:  # optimal_inexact: measure how far the point is outside the constraints
            zz = np.asarray(z, dtype=float)
            r = self._C @ zz
            self.last_violation = float(max(
                np.max(zz[:nb] - self._bu[:nb], initial=0.0),
                np.max(self._bl[:nb] - zz[:nb], initial=0.0),
                np.max(r - self._bu[nb:], initial=0.0),
                np.max(self._bl[nb:] - r, initial=0.0)))
        if not ok:  # start the next solve from a clean working set
            self._setup(f)
        elif "lam" in info:
            self._lam = np.array(info["lam"])  # a copy: last_sense reads it later
        return BackendResult(np.array(z) if ok else None, ok, self._FLAGS.get(flag, str(flag)),
                             int(info.get("iterations", -1)), dt)


class OsqpBackend:
    """OSQP: ``setup`` once, then ``update(q, l, u)`` + warm-started ``solve`` per step."""

    name = "osqp"

    def __init__(self, H: np.ndarray, C: np.ndarray, lb: np.ndarray, ub: np.ndarray, *,
                 eps: float = 1e-9, max_iter: int = 20000, polish: bool = False) -> None:
        import osqp
        from scipy import sparse

        nz = H.shape[0]
        nb = lb.size
        self._nb = nb
        Ab = sparse.hstack([sparse.eye(nb), sparse.csc_matrix((nb, nz - nb))]) if nb else None
        A = sparse.vstack([Ab, sparse.csc_matrix(C)]) if nb else sparse.csc_matrix(C)
        m = A.shape[0]
        self._l = np.full(m, -np.inf)
        self._u = np.full(m, np.inf)
        self._l[:nb], self._u[:nb] = lb, ub
        self._solver = osqp.OSQP()
        self._solver.setup(
            sparse.triu(sparse.csc_matrix(H), format="csc"), np.zeros(nz), A.tocsc(),
            self._l, self._u, eps_abs=eps, eps_rel=eps, max_iter=max_iter, polishing=polish,
            verbose=False,
        )

    def solve(self, f: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> BackendResult:
        nb = self._nb
        self._l[nb:] = lower
        self._u[nb:] = upper
        t0 = time.perf_counter()
        self._solver.update(q=f, l=self._l, u=self._u)
        res = self._solver.solve(raise_error=False)
        dt = time.perf_counter() - t0
        status = str(res.info.status)
        ok = res.info.status_val in (1, 2)  # solved, solved inaccurate
        return BackendResult(np.array(res.x) if ok else None, ok, status, int(res.info.iter), dt)


class ClarabelBackend:
    """Clarabel with fixed cones; ``update(q, b)`` per step (presolve disabled)."""

    name = "clarabel"

    def __init__(self, H: np.ndarray, C: np.ndarray, lb: np.ndarray, ub: np.ndarray, *,
                 tol: float = 1e-10) -> None:
        import clarabel
        from scipy import sparse

        nz = H.shape[0]
        nb = lb.size
        E = np.eye(nz)[:nb]
        fb_u, fb_l = np.isfinite(ub), np.isfinite(lb)
        self._C = C
        # rows: +bounds (finite ub), -bounds (finite lb), +C (upper, all finite), -C (lower)
        self._has_lower: np.ndarray | None = None
        self._parts = (E[fb_u], -E[fb_l], ub[fb_u], -lb[fb_l])
        self._clarabel, self._sparse = clarabel, sparse
        self._P = sparse.triu(sparse.csc_matrix(H), format="csc")
        self._nz = nz
        self._tol = tol
        self._solver = None

    def _build(self, f, lower, upper):
        clarabel, sparse = self._clarabel, self._sparse
        Eu, El, bu, bl = self._parts
        self._has_lower = np.isfinite(lower)
        A = np.vstack([Eu, El, self._C, -self._C[self._has_lower]])
        b = np.concatenate([bu, bl, upper, -lower[self._has_lower]])
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False
        settings.tol_gap_abs = settings.tol_gap_rel = self._tol
        settings.tol_feas = self._tol
        settings.tol_ktratio = 1e-8
        cones = [clarabel.NonnegativeConeT(A.shape[0])]
        self._solver = clarabel.DefaultSolver(self._P, f, sparse.csc_matrix(A), b, cones,
                                              settings)

    def solve(self, f: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> BackendResult:
        t0 = time.perf_counter()
        if self._solver is None or not np.array_equal(np.isfinite(lower), self._has_lower):
            self._build(f, lower, upper)
        else:
            _, _, bu, bl = self._parts
            b = np.concatenate([bu, bl, upper, -lower[self._has_lower]])
            self._solver.update(q=f, b=b)
        sol = self._solver.solve()
        dt = time.perf_counter() - t0
        status = str(sol.status)
        ok = status in ("Solved", "AlmostSolved")
        return BackendResult(np.array(sol.x) if ok else None, ok, status, int(sol.iterations),
                             dt)


BACKENDS = {"daqp": DaqpBackend, "osqp": OsqpBackend, "clarabel": ClarabelBackend}


def make_backend(name: str, H: np.ndarray, C: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                 **options: Any) -> DaqpBackend | OsqpBackend | ClarabelBackend:
    """Instantiate the backend called ``name`` (one of :data:`BACKENDS`)."""
    if name not in BACKENDS:
        raise InputError("backend", name, f"must be one of {', '.join(BACKENDS)}")
    return BACKENDS[name](H, C, lb, ub, **options)
