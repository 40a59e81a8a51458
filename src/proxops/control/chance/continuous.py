"""Continuous-thrust (B-spline) chance-constrained MPC along an NRHO (thesis Secs. 4.3-4.4).

The acceleration over the horizon ``[t_k, t_{k+N}]`` is ``u(t) = sum_i B_{i,q}(t) zeta_i``
(2.65), clamped knots ``[t_k x (q+1), t_{k+1} .. t_{k+N-1}, t_{k+N} x (q+1)]`` (notes 5.2:
standard clamped splines, ``q = 4`` gives ``n_c = N + q = 44``), through the shared
:class:`~proxops.numerics.bspline.ClampedBSpline`. The grid is uniform, so in local time
``t - t_k`` the basis is the same at every step; only the STMs change.

Prediction (4.38) on the LOS samples: ``x_S = F x_k + G_zeta zeta_S + G_dx (1 (x) m)`` with
``B_zeta_i(t_s) = int_{t_k}^{t_s} Phi(t_s, tau) B B_i(tau) dtau`` (4.37) computed as
``Phi(t_s, t_k) int Phi(tau, t_k)^-1 B B_i(tau) dtau`` by composite Simpson quadrature on the
STM table's sub-grid (``n_quad`` points per LOS sub-interval). Constraints: tightened LOS rows
(:mod:`.tightening`), ``|u(t_{j,m})| <= u_bar`` at ``n_u`` samples per interval (4.42)-(4.43),
continuity of ``(u, u', u'')`` with the previous plan at ``t_k`` (zero at ``k = 0``) as
equality rows (with clamped knots they fix ``zeta_1..zeta_3``, notes 11.7), and at ``k = 0``
the terminal equality ``x(t_N) = x_f`` (4.44); for ``k >= 1`` the gated terminal penalty of the
impulsive program. Cost: ``gamma_zeta |zeta|^2`` (4.3) with ``zeta`` in um/s^2 (the thesis
does not give ``gamma_zeta`` or its units, notes 9.7 [AMB]) plus the terminal penalty.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from proxops.astro.crtbp.relative import RelativeStmTable
from proxops.control.chance.plan import ChancePlan
from proxops.control.chance.tightening import ChanceTarget, CompactRows, chi2_level
from proxops.control.qp_backends import make_backend
from proxops.numerics.bspline import ClampedBSpline
from proxops.sets.los_cone import LosCone
from proxops.validation import InputError, require_positive

__all__ = ["ContinuousChanceMpc", "ContinuousMpcSettings"]

_SU = 1e-6  # solver unit of the control points: um/s^2


@dataclass(frozen=True)
class ContinuousMpcSettings(ChanceTarget):
    """Tuning of the continuous program (thesis Sec. 4.5.3, notes 9.5-9.7)."""

    n_intervals: int = 40
    dt_s: float = 540.0
    n_los: int = 2
    n_u: int = 4
    degree: int = 4
    n_quad: int = 10
    u_max_m_s2: tuple[float, float, float] = (1e-4, 1e-4, 1e-4)
    gamma_rho: float = 1e6
    gamma_rhodot: float = 0.0
    gamma_zeta: float = 1.0
    p: float = 0.95
    alpha_thesis_rounding: bool = True
    rho_f_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    backend: str = "daqp"
    tightening: str = "thesis"
    tightening_end: str = "horizon"
    """[AMB] ``"horizon"``: the LOS rows are tightened over the whole sliding horizon
    ``[t_k, t_{k+N}]`` (notes 6.2); ``"t_f"``: only up to the manoeuvre's end ``t_N``."""
    eliminate_fixed: bool = True
    """Solve for the free control points only: the continuity rows ``(u, u', u'')(t_k)`` =
    the previous plan's (zero at ``k = 0``) fix the first ``3`` control points (clamped knots,
    notes 11.7), which are computed from them (a 9 x 9 triangular system) and substituted
    into the cost and the other rows: 123 instead of 132 variables and no equality rows, the
    same minimizer (docs/BENCHMARKS.md). ``False``: the full program with the equalities."""
    warm_start: str = "previous-step"
    """DAQP's starting working set at step ``k``: ``"previous-step"``, step ``k - 1``'s
    optimal working set at the same constraint indices; ``"shifted"``, that set moved one
    interval forward (LOS sample ``s`` -> ``s - n_los``, acceleration sample ``m`` ->
    ``m - n_u``); ``"workspace"``, whatever step ``k``'s own workspace last held (the
    previous run's solve of the same step in a campaign, empty in the first; the behaviour
    before this option existed). Measured in docs/BENCHMARKS.md."""
    horizon_end: str = "sliding"
    """[AMB] ``"sliding"``: the horizon slides past ``t_N`` with the gated terminal penalty on
    every node at or after ``t_N`` (notes 6.2-6.3); ``"t_f"``: a horizon that shrinks to the
    manoeuvre's end, emulated on the fixed-length program: the LOS rows after ``t_N`` are
    dropped and only the node ``t_N`` carries the terminal penalty."""

    def __post_init__(self) -> None:
        if self.warm_start not in ("previous-step", "shifted", "workspace"):
            raise InputError("warm_start", self.warm_start,
                             "must be previous-step, shifted or workspace")
        if self.tightening_end not in ("horizon", "t_f"):
            raise InputError("tightening_end", self.tightening_end, "must be horizon or t_f")
        if self.horizon_end not in ("sliding", "t_f"):
            raise InputError("horizon_end", self.horizon_end, "must be sliding or t_f")
        for name in ("n_intervals", "n_los", "n_u", "degree", "n_quad"):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise InputError(name, v, "must be an integer >= 1")
        if self.n_quad % 2:
            raise InputError("n_quad", self.n_quad, "must be even (composite Simpson)")
        if self.degree < 3:
            raise InputError("degree", self.degree, "must be >= 3 (u, u', u'' continuity)")
        require_positive("dt_s", self.dt_s)
        if len(self.u_max_m_s2) != 3 or min(self.u_max_m_s2) <= 0:
            raise InputError("u_max_m_s2", self.u_max_m_s2, "must be 3 numbers > 0")
        if self.gamma_zeta <= 0:
            raise InputError("gamma_zeta", self.gamma_zeta, "must be > 0")
        chi2_level(self.p)


@dataclass
class _Data:
    F: np.ndarray
    Gz: np.ndarray       # (nS*6, 3 n_c) [m or m/s per um/s^2]
    Gdx: np.ndarray
    rows: np.ndarray
    mask: np.ndarray
    term_idx: np.ndarray
    backends: dict
    compact: CompactRows | None = None  # the active rows of the tightening
    term_G: np.ndarray | None = None    # Gz rows of the weighted terminal components


class ContinuousChanceMpc:
    """Robust (or nominal) B-spline MPC on a precomputed LVLH STM table with step
    ``dt / (n_los n_quad)`` and at least ``2 N n_los n_quad`` steps."""

    def __init__(self, table: RelativeStmTable, settings: ContinuousMpcSettings,
                 cone: LosCone) -> None:
        s = settings
        self.settings, self.cone, self.table = s, cone, table
        h = s.dt_s / (s.n_los * s.n_quad)
        if abs(table.h - h) > 1e-9 * s.dt_s:
            raise InputError("table.h", table.h, f"must equal dt/(n_los n_quad) = {h}")
        need = (2 * s.n_intervals - 1) * s.n_los * s.n_quad
        if table.step_stm.shape[0] < need:
            raise InputError("table", table.step_stm.shape[0], f"needs >= {need} steps")
        self.alpha = s.alpha
        self.A, self.b = cone.A, cone.b
        N = s.n_intervals
        self.spline = ClampedBSpline(np.arange(N + 1) * s.dt_s, s.degree)
        self.n_c = self.spline.n_coeffs
        M = N * s.n_los * s.n_quad
        self._tau = np.arange(M + 1) * h
        self._Bq = self.spline.basis(self._tau)  # (M+1, n_c)
        tu = (np.arange(N)[:, None] * s.dt_s + np.arange(1, s.n_u + 1)[None, :] * s.dt_s
              / s.n_u).ravel()
        self._Ku = np.kron(self.spline.basis(tu), np.eye(3))  # (3 N n_u, 3 n_c)
        self._K0 = np.vstack([np.kron(self.spline.basis([0.0], nu), np.eye(3))
                              for nu in range(3)])  # (9, 3 n_c)
        # the control points the continuity rows fix (clamped knots: the first 3, notes 11.7)
        fix = np.flatnonzero((self._K0 != 0).any(axis=0))
        self._fix = fix if fix.size == self._K0.shape[0] else None
        self._ws: tuple[int, np.ndarray] | None = None  # (k, optimal working set of step k)
        # composite Simpson weights from 0 to every sample (samples at multiples of n_quad)
        nS = N * s.n_los
        W = np.zeros((nS, M + 1))
        for si in range(nS):
            m = (si + 1) * s.n_quad
            w = np.ones(m + 1)
            w[1:m:2], w[2:m:2] = 4.0, 2.0
            W[si, :m + 1] = w * h / 3.0
        self._W = W
        self._steps: dict[int, _Data] = {}

    @property
    def n_samples(self) -> int:
        return self.settings.n_intervals * self.settings.n_los

    def step_data(self, k: int) -> _Data:
        """Prediction blocks of step ``k`` (built once, cached)."""
        if k in self._steps:
            return self._steps[k]
        s = self.settings
        N, nl, nq = s.n_intervals, s.n_los, s.n_quad
        nS, M = N * nl, N * nl * nq
        P = self.table.cumulative(k * nl * nq, M)
        ms = (np.arange(nS) + 1) * nq
        Ps = P[ms]
        Pinv = np.linalg.inv(P)
        Y = Pinv[:, :, 3:6]  # Phi(tau, t_k)^-1 B
        # (4.37) by Simpson: S_s = sum_q W_sq Phi(tau_q, t_k)^-1 B B_i(tau_q), as one GEMM
        Q = Y.shape[0]
        T = (Y[:, :, None, :] * self._Bq[:, None, :, None]).reshape(Q, -1)  # (q, a, i, b)
        S = (self._W @ T).reshape(nS, 6, 3 * self.n_c)
        Gz = _SU * np.matmul(Ps, S).reshape(nS * 6, 3 * self.n_c)
        nodes = Pinv[::nl * nq]  # (N+1)
        Phi = np.matmul(Ps[:, None], nodes[None])  # Phi(t_s, t_k) Phi(t_i, t_k)^-1
        j = np.arange(nS) // nl + 1
        mask = np.arange(N + 1)[None, :] <= (j[:, None] - 1)
        mask[-1, N] = True
        Phi *= mask[:, :, None, None]
        rows = np.matmul(self.A, Phi)
        node = np.arange(1, N + 1) * nl - 1
        after = k + np.arange(1, N + 1) >= N  # nodes at or after t_N (gate h(k + j - N))
        if s.horizon_end == "t_f":
            after = k + np.arange(1, N + 1) == N  # shrinking horizon: only the node t_N
        term_idx = node[after] if k > 0 else np.array([nS - 1])
        d = _Data(Ps, Gz, Phi.sum(axis=1), rows, mask, term_idx, {}, CompactRows(rows, mask))
        comp, _w = self._terminal_weights()
        d.term_G = Gz[(6 * term_idx[:, None] + comp[None, :]).ravel()]
        self._steps[k] = d
        return d

    def _terminal_weights(self):
        s = self.settings
        w = np.sqrt(np.array([s.gamma_rho] * 3 + [s.gamma_rhodot] * 3))
        comp = np.flatnonzero(w > 0)
        return comp, w[comp]

    def _hessian(self, k: int, kind: str) -> np.ndarray:
        """``2 (gamma_zeta I + sum G_s' W G_s)`` (4.3 with the gated terminal penalty)."""
        s = self.settings
        d = self.step_data(k)
        H = s.gamma_zeta * np.eye(3 * self.n_c)
        if kind != "hard":
            comp, w = self._terminal_weights()
            for si in d.term_idx:
                Gs = d.Gz[6 * si + comp]
                H = H + (w[:, None] * Gs).T @ (w[:, None] * Gs)
        return 2.0 * H

    def _backend(self, k: int, kind: str):
        """Solver workspace of step ``k`` and the full rows ``[LOS; |u| samples; continuity
        (9); terminal equality (hard only)]``. With :attr:`ContinuousMpcSettings.
        eliminate_fixed` the workspace holds the reduced program of :meth:`_reduction`."""
        d = self.step_data(k)
        if kind in d.backends:
            return d.backends[kind]
        s = self.settings
        nv = 3 * self.n_c
        C_los = np.matmul(self.A, d.Gz.reshape(-1, 6, nv)).reshape(-1, nv)
        rows = [C_los, self._Ku, self._K0]
        if kind == "hard":
            rows.append(d.Gz[-6:])
        C = np.vstack(rows)
        H = self._hessian(k, kind)
        red = self._reduction(H, C) if s.eliminate_fixed and self._fix is not None else None
        if red is None:
            be = make_backend(s.backend, H, C, np.zeros(0), np.zeros(0))
        else:
            fr, rk = red["free"], red["rows"]
            be = make_backend(s.backend, H[np.ix_(fr, fr)], np.ascontiguousarray(C[rk][:, fr]),
                              np.zeros(0), np.zeros(0))
        be.reduction = red
        d.backends[kind] = (be, C)
        return d.backends[kind]

    def _shift(self, old: np.ndarray) -> np.ndarray:
        """A working set of step ``k - 1`` moved one interval forward (``"shifted"``): the
        LOS rows by ``5 n_los``, the acceleration rows by ``3 n_u``; other rows as they are."""
        s = self.settings
        new = old.copy()
        n_los = self.n_samples * self.A.shape[0]
        n_u = self._Ku.shape[0]
        for a, n, d in ((0, n_los, self.A.shape[0] * s.n_los), (n_los, n_u, 3 * s.n_u)):
            new[a:a + n - d] = old[a + d:a + n]
            new[a + n - d:a + n] = 0
        return new

    def _reduction(self, H: np.ndarray, C: np.ndarray) -> dict[str, np.ndarray]:
        """The program without the control points fixed by the continuity rows.

        With ``z = [z_x; z_r]`` (``z_x`` the fixed coordinates), ``K0_x z_x = u0`` gives
        ``z_x``; substituted: ``min 1/2 z_r' H_rr z_r + (f_r + H_rx z_x)' z_r`` subject to the
        other rows ``lower - C_x z_x <= C_r z_r <= upper - C_x z_x`` (the constant dropped):
        the same minimizer as the full program, whose continuity rows then hold exactly.
        """
        fx = self._fix
        fr = np.setdiff1d(np.arange(H.shape[0]), fx)
        n0 = self.n_samples * self.A.shape[0] + self._Ku.shape[0]  # first continuity row
        cont = np.arange(n0, n0 + self._K0.shape[0])
        rk = np.setdiff1d(np.arange(C.shape[0]), cont)
        return {"fixed": fx, "free": fr, "rows": rk, "cont": cont,
                "K0x": self._K0[:, fx], "Cx": C[rk][:, fx], "Hrx": H[np.ix_(fr, fx)]}


    def prepare(self, steps: range | None = None) -> float:
        """Build the data and workspaces of the given steps (all by default) [s]."""
        w0 = time.perf_counter()
        for k in steps if steps is not None else range(self.settings.n_intervals):
            self._backend(k, "soft")
            if k == 0:
                self._backend(0, "hard")
        return time.perf_counter() - w0

    def predict_next_node(self, k: int, x: np.ndarray, zeta: np.ndarray,
                          offset_s: float = 0.0) -> np.ndarray:
        """Nominal state at ``t_{k+1}`` from ``x`` at ``t_k`` under plan ``zeta`` (4.48).

        Parameters
        ----------
        k : int
            MPC step (the interval ``[t_k, t_{k+1})``).
        x : (6,) array
            State at ``t_k`` [m, m/s].
        zeta : (n_c, 3) array
            Control points of the plan in force [m/s^2].
        offset_s : float
            Local time of that plan at ``t_k`` [s]: 0 for the plan solved at step ``k``,
            ``(k - k') dt`` when the plan of an earlier step ``k'`` is replayed after an
            infeasible QP (``infeasible_action = "previous-plan"``).

        Returns
        -------
        (6,) array, the predicted pre-impulse state at ``t_{k+1}``.
        """
        d = self.step_data(k)
        si = self.settings.n_los - 1
        if offset_s == 0.0:
            return d.F[si] @ x + d.Gz[6 * si:6 * si + 6] @ (np.ravel(zeta) / _SU)
        # (4.48) integral of the replayed plan over its local times [offset, offset + dt]:
        # Phi(t_{k+1}, t_k) int Phi(tau, t_k)^-1 B u(offset + tau - t_k) dtau, by the same
        # composite Simpson rule as (4.37)
        s = self.settings
        m = s.n_los * s.n_quad
        P = self.table.cumulative(k * m, m)
        Y = np.linalg.inv(P)[:, :, 3:6]
        u = self.accel(zeta, np.minimum(offset_s + self._tau[:m + 1], self.spline.tf))
        integral = np.einsum("q,qab,qb->a", self._W[si, :m + 1], Y, u)
        return d.F[si] @ x + P[m] @ integral

    def accel(self, zeta: np.ndarray, tau: np.ndarray | float, nu: int = 0) -> np.ndarray:
        """``u`` (or its ``nu``-th derivative) of a plan at local times ``tau`` [m/s^2]."""
        return self.spline.evaluate(zeta, np.atleast_1d(tau), nu)

    def _vectors(self, k: int, x: np.ndarray, mean: np.ndarray | None,
                 cov: np.ndarray | None, u_state: np.ndarray | None,
                 kind: str, relax_m: float = 0.0
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Linear cost and row bounds of step ``k`` (``z`` = control points in um/s^2); also
        the state-dependent prediction ``c`` (4.38) of the LOS samples. ``relax_m`` is added
        to every LOS row's bound (:meth:`plan_least_violation`)."""
        s = self.settings
        mean = np.zeros(6) if mean is None else np.asarray(mean, float)
        d = self.step_data(k)
        c = d.F @ x + d.Gdx @ mean
        b = np.tile(self.b, self.n_samples)
        # samples after the manoeuvre's end t_N (absolute sample index > N n_los)
        late = k * s.n_los + np.arange(1, self.n_samples + 1) > s.n_intervals * s.n_los
        if cov is not None and np.any(cov):
            bt = d.compact.tightening(np.asarray(cov, float), self.alpha, s.tightening, s.p)
            if s.tightening_end == "t_f":
                bt[late] = 0.0
            b = b + bt.ravel()
        up_los = b - (c @ self.A.T).ravel() + relax_m
        if s.horizon_end == "t_f":
            up_los = np.where(np.repeat(late, self.A.shape[0]), np.inf, up_los)
        umax = np.tile(np.asarray(s.u_max_m_s2) / _SU, self._Ku.shape[0] // 3)
        u0 = (np.zeros(9) if u_state is None else np.asarray(u_state, float).ravel()) / _SU
        lower = [np.full(up_los.size, -np.inf), -umax, u0]
        upper = [up_los, umax, u0]
        f = np.zeros(3 * self.n_c)
        if kind == "hard":
            eq = s.x_f - c[-1]  # (4.44) terminal equality at k = 0
            lower.append(eq)
            upper.append(eq)
        else:
            # gradient of the gated terminal penalty, one product (see _hessian)
            comp, w = self._terminal_weights()
            f += 2.0 * (d.term_G.T @ (w**2 * (c[d.term_idx][:, comp] - s.x_f[comp])).ravel())
        return f, np.concatenate(lower), np.concatenate(upper), c

    def qp_data(self, k: int, x: np.ndarray, mean: np.ndarray | None = None,
                cov: np.ndarray | None = None, u_state: np.ndarray | None = None,
                kind: str = "soft") -> dict[str, np.ndarray]:
        """The QP of step ``k`` as arrays (for cross-checks and the cvxpy baseline):
        ``min 1/2 z'Hz + f'z, lower <= C z <= upper`` with ``z`` the control points in um/s^2
        (``H`` is the backend's Hessian)."""
        _be, C = self._backend(k, kind)
        f, lo, hi, _c = self._vectors(k, x, mean, cov, u_state, kind)
        return {"H": self._hessian(k, kind), "f": f, "C": C, "lower": lo, "upper": hi}

    def plan_least_violation(self, k: int, x: np.ndarray, mean: np.ndarray | None = None,
                             cov: np.ndarray | None = None, u_state: np.ndarray | None = None,
                             rel_tol: float = 1e-3, abs_tol_m: float = 1e-3,
                             max_relax_m: float = 1e9) -> tuple[ChancePlan, float]:
        """The least-violation plan of a step whose program failed (``infeasible_action =
        "least-violation"``, notes 11.10 [AMB]).

        The smallest uniform relaxation ``s >= 0`` [m] of the LOS rows, ``A_S x_S <= b_S +
        b_dx + s 1`` (every other row as it is: acceleration bounds, continuity), for which
        the program of :meth:`plan` solves, found by doubling from ``abs_tol_m`` and bisection
        to ``max(abs_tol_m, rel_tol s)``; the returned plan is :meth:`plan`'s at the upper end
        of the final bracket (its cost minimized on the relaxed rows). The feasible set grows
        with ``s``, so for an infeasible program the bracket holds the Chebyshev (minimax)
        violation ``s* = min {s : exists z, rows hold with + s}``, an LP. Returns the plan and
        ``s``; a plan with ``ok`` false if no ``s <= max_relax_m`` solves.
        """
        lo, hi = 0.0, abs_tol_m
        best = self.plan(k, x, mean, cov, u_state, relax_m=hi)
        while not best.ok and hi < max_relax_m:
            lo, hi = hi, 4.0 * hi
            best = self.plan(k, x, mean, cov, u_state, relax_m=hi)
        if not best.ok:
            return best, hi
        while hi - lo > max(abs_tol_m, rel_tol * hi):
            mid = 0.5 * (lo + hi)
            p = self.plan(k, x, mean, cov, u_state, relax_m=mid)
            if p.ok:
                hi, best = mid, p
            else:
                lo = mid
        return best, hi

    def plan(self, k: int, x: np.ndarray, mean: np.ndarray | None = None,
             cov: np.ndarray | None = None, u_state: np.ndarray | None = None,
             relax_m: float = 0.0) -> ChancePlan:
        """Solve step ``k`` from ``x``; ``u_state`` = rows ``(u, u', u'')`` at ``t_k`` of the
        previous plan (3 x 3, zero at ``k = 0``); ``relax_m`` [m] added to every LOS row's
        bound (0: the program itself)."""
        w0 = time.perf_counter()
        d = self.step_data(k)
        kinds = ["hard", "soft"] if k == 0 else ["soft"]
        res, kind = None, kinds[0]
        c = None
        attempts: list[str] = []
        s = self.settings
        warm = (self._ws[1] if s.warm_start != "workspace" and s.backend == "daqp"
                and self._ws is not None and self._ws[0] == k - 1 else None)
        if warm is not None and s.warm_start == "shifted":
            warm = self._shift(warm)
        self._ws = None
        for kind in kinds:
            be, C = self._backend(k, kind)
            f, lo, hi, c = self._vectors(k, x, mean, cov, u_state, kind, relax_m)
            red = be.reduction
            if red is None:
                ff, ll, hh = f, lo, hi
            else:
                # (u, u', u'')(t_k) = K0 z fixes z_x: substitute it (see _reduction)
                zx = np.linalg.solve(red["K0x"], lo[red["cont"]])
                sh = red["Cx"] @ zx
                ff = f[red["free"]] + red["Hrx"] @ zx
                ll, hh = lo[red["rows"]] - sh, hi[red["rows"]] - sh
            sense = None
            if warm is not None and kind == "soft" and warm.size == ll.size:
                sense = warm.copy()
                eq = ll == hh  # equality rows stay in the working set (DAQP: active, fixed)
                sense[eq] = 5
            res = be.solve(ff, ll, hh) if sense is None else be.solve(ff, ll, hh, sense=sense)
            if res.ok and red is not None:
                z = np.empty(C.shape[1])
                z[red["fixed"]], z[red["free"]] = zx, res.z
                res = type(res)(z, res.ok, res.status, res.iterations, res.solve_time)
            if res.ok:
                r = C @ res.z
                viol = float(max(np.max(r - hi), np.max(lo - r)))
                if viol > 1e-6 * (1.0 + float(np.max(np.abs(hi[np.isfinite(hi)])))):
                    attempts.append(f"rejected_{res.status}")
                    res = type(res)(None, False, f"inaccurate (rows violated by {viol:.3g})",
                                    res.iterations, res.solve_time)
                    continue
                attempts.append(res.status)
                last = getattr(be, "last_sense", None)
                if last is not None:  # the soft program's part (hard: terminal rows last)
                    m_soft = (C.shape[0] - (6 if kind == "hard" else 0)
                              - (0 if red is None else red["cont"].size))
                    self._ws = (k, last[:m_soft])
                break
            attempts.append(res.status)
        zeta = None if not res.ok else res.z.reshape(self.n_c, 3) * _SU
        pred = None if zeta is None else c + (d.Gz @ (zeta.ravel() / _SU)).reshape(-1, 6)
        return ChancePlan(k, zeta, res.ok, res.status, res.solve_time,
                          time.perf_counter() - w0 - res.solve_time, kind, pred,
                          res.iterations, tuple(attempts))
