"""Impulsive chance-constrained MPC along an NRHO (thesis Secs. 4.3-4.4, notes Secs. 5-6).

At MPC step ``k`` the horizon is ``[t_k, t_{k+N}]`` (it slides past ``t_f``, notes 6.2) with
impulses ``dV_k .. dV_{k+N}`` at the nodes and LOS samples ``t_{k+j,l}`` (4.30). The condensed
stochastic prediction (4.38)-(4.39), with the [FIX]ed blocks of notes 5.3::

    x_S = F x_k + G_dV dV_S + G_dx (1 (x) m)

``F = Phi(t_{j,l}, t_k)``; ``G_dV`` block ``Phi(t_{j,l}, t_i) B`` for ``i <= j-1`` and ``B`` for
the final sample with ``i = N`` (the final sample is after the braking impulse); ``G_dx`` the
same with ``Phi`` and ``I``. Constraints: the tightened LOS rows ``A_S x_S <= b_S + b_dx``
(:mod:`.tightening`), the box ``|dV| <= dV_bar`` (4.5). Cost: ``dV_S^T dV_S`` plus, for
``k >= 1``, the terminal penalty ``(x - x_f)^T Q_xf (x - x_f)`` on the node samples whose
absolute time is ``>= t_N`` (Heaviside gating of (3.47)-(3.50), notes 6.3 [AMB]: node samples
only). At ``k = 0`` the open-loop program (4.44) imposes ``x(t_N) = x_f`` as an equality
(the row dropped from the printed (4.44), notes 5.4 [FIX]); if that QP is infeasible the soft
terminal cost is used instead (notes 5.4 [AMB]).

The non-robust baseline (notes 6.4) is the same program with zero mean and covariance.

Everything that does not depend on the measured state or the disturbance estimate (the
prediction blocks, the Hessian, the constraint matrix) is built once per step index ``k`` and
reused by every run of a campaign; per step only vectors change (thesis Algorithm 2 steps 2-3
precompute the same data). Variables are scaled to mm/s for the solver (notes 11.9); the
objective is the thesis's in SI.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numba as nb
import numpy as np

from proxops.astro.crtbp.relative import RelativeStmTable
from proxops.control.chance.plan import ChancePlan
from proxops.control.chance.tightening import ChanceTarget, CompactRows, chi2_level
from proxops.control.qp_backends import make_backend
from proxops.sets.los_cone import LosCone
from proxops.validation import InputError, require_positive

__all__ = ["ImpulsiveChanceMpc", "ImpulsiveMpcSettings"]


def be_rows(be) -> np.ndarray:
    """The general constraint rows of a backend (for the post-solve check)."""
    return be.rows_matrix

_SV = 1e-3  # solver unit of the impulses: mm/s
_EMPTY = np.zeros(0)  # "no tightening" for _step_vectors


def _cone_mirror(A: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """The permutation ``m`` of the cone's rows under the ``y <-> z`` mirror (row ``j`` of
    the mirrored cone is row ``m[j]``), or ``None`` if the cone is not symmetric."""
    sw = A[:, [0, 2, 1, 3, 5, 4]]  # (y, z) and (vy, vz) exchanged
    m = np.full(A.shape[0], -1)
    for j in range(A.shape[0]):
        hit = np.flatnonzero(np.all(np.abs(A - sw[j]) <= 1e-12 * (1 + np.abs(A)), axis=1)
                             & (np.abs(b - b[j]) <= 1e-12 * (1 + abs(b[j]))))
        if hit.size != 1:
            return None
        m[j] = hit[0]
    return m if np.unique(m).size == m.size else None


def _projection_tables(A3: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """Tables for the Euclidean projection onto ``{r : A3 r <= g}`` in 3-D by enumeration.

    For every set ``S`` of at most 3 linearly independent faces (sizes ascending) the KKT
    point of the projection of ``p`` with ``S`` active is ``lam_S = (A_S A_S^T)^-1 v_S``,
    ``r = p - A_S^T lam_S`` with ``v = A3 p - g``: returned as ``L v`` and ``Q v`` with
    ``L = E_S^T (A_S A_S^T)^-1 E_S`` (m x m) and ``Q = A_S^T (A_S A_S^T)^-1 E_S`` (3 x m),
    returned as ``A3^T``, the stacked ``[L; Q]`` (n_sets, m + 3, m), the faces' masks and
    the index of each set (a tuple of faces).
    """
    from itertools import combinations

    m = A3.shape[0]
    Ls, Qs, masks = [], [], []
    for size in (1, 2, 3):
        for S in combinations(range(m), size):
            As = A3[list(S)]
            if np.linalg.matrix_rank(As) < size:
                continue
            Minv = np.linalg.inv(As @ As.T)
            E = np.zeros((size, m))
            E[np.arange(size), list(S)] = 1.0
            Ls.append(E.T @ Minv @ E)
            Qs.append(As.T @ Minv @ E)
            masks.append(np.isin(np.arange(m), S))
    index = {tuple(np.flatnonzero(mk)): i for i, mk in enumerate(masks)}
    return (np.ascontiguousarray(A3.T), np.concatenate([np.array(Ls), np.array(Qs)], axis=1),
            np.array(masks), index)


@nb.njit(cache=True, fastmath=False)
def _projection_set(A3T: np.ndarray, LQ: np.ndarray, masks: np.ndarray, p: np.ndarray,
                    g: np.ndarray, hint: np.ndarray) -> int:
    """Index of the face set (rows of ``masks``) active at the projection of ``p`` onto
    ``{r : A3 r <= g}``, -1 if ``p`` is inside (or no set passes); compiled.

    The KKT point of set ``i`` is ``lam = L_i v``, ``r = p - Q_i v`` with ``v = A3 p - g``
    (:func:`_projection_tables`); it is the projection iff ``lam >= 0`` and ``A3 r <= g``
    (to ``1e-9 (1 + max |g|)``). The set equal to ``hint`` is tested first, then every set
    in the table's order."""
    m = g.size
    tol = 1e-9 * (1.0 + np.abs(g).max())
    v = np.empty(m)
    for j in range(m):
        v[j] = p[0] * A3T[0, j] + p[1] * A3T[1, j] + p[2] * A3T[2, j] - g[j]
    if v.max() <= tol:
        return -1
    n_sets = LQ.shape[0]
    first = -1
    for i in range(n_sets):  # the hint's set, if it is in the table
        same = True
        for j in range(m):
            if masks[i, j] != hint[j]:
                same = False
                break
        if same:
            first = i
            break
    out = np.empty(m + 3)
    for t in range(-1, n_sets):
        i = first if t < 0 else t
        if i < 0 or (t >= 0 and i == first):
            continue
        for a in range(m + 3):
            acc = 0.0
            for j in range(m):
                acc += LQ[i, a, j] * v[j]
            out[a] = acc
        ok = True
        for j in range(m):
            if out[j] < -tol:
                ok = False
                break
        if ok:
            r0, r1, r2 = p[0] - out[m], p[1] - out[m + 1], p[2] - out[m + 2]
            for j in range(m):
                if r0 * A3T[0, j] + r1 * A3T[1, j] + r2 * A3T[2, j] - g[j] > tol:
                    ok = False
                    break
        if ok:
            return i
    return -1


@nb.njit(cache=True, fastmath=False)
def _step_vectors(F: np.ndarray, Gdx: np.ndarray, x: np.ndarray, mean: np.ndarray,
                  A: np.ndarray, b: np.ndarray, bt: np.ndarray, term_idx: np.ndarray,
                  comp: np.ndarray, w2: np.ndarray, x_f: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The state-dependent data of one step in one compiled pass (no temporaries).

    ``c_s = F_s x + Gdx_s m`` (the free response of (4.38), per sample ``s``); the LOS rows'
    bounds ``up = b + b_dx - A c_s`` (``bt`` the tightening ``b_dx``, empty for none); the
    terminal residuals ``r = w^2 (c_s - x_f)`` of the weighted components ``comp`` at the
    samples ``term_idx`` (the gradient ``2 G^T Q (c - x_f)`` of (3.47)-(3.50) is ``term_G^T
    r``)."""
    n_s = F.shape[0]
    nr, nx = A.shape
    c = np.empty((n_s, nx))
    up = np.empty(n_s * nr)
    for s in range(n_s):
        for a in range(nx):
            acc = 0.0
            for j in range(nx):
                acc += F[s, a, j] * x[j] + Gdx[s, a, j] * mean[j]
            c[s, a] = acc
        for r in range(nr):
            acc = 0.0
            for a in range(nx):
                acc += A[r, a] * c[s, a]
            t = s * nr + r
            up[t] = (b[t] + bt[t] if bt.size else b[t]) - acc
    nc = comp.size
    res = np.empty(term_idx.size * nc)
    for i in range(term_idx.size):
        for j in range(nc):
            res[i * nc + j] = w2[j] * (c[term_idx[i], comp[j]] - x_f[comp[j]])
    return c, up, res


@dataclass(frozen=True)
class ImpulsiveMpcSettings(ChanceTarget):
    """Tuning of the impulsive program (thesis Sec. 4.5, notes 9.5 / 9.7).

    ``n_intervals`` N, ``dt_s`` the sampling interval, ``n_los`` LOS samples per interval,
    ``dv_max_m_s`` the per-axis bound, ``gamma_rho`` / ``gamma_rhodot`` the terminal weights
    (SI), ``p`` the chance level (``alpha = chi2_6^-1(p)``, rounded as the thesis), ``rho_f_m``
    the final point, ``backend`` the QP solver, ``hard_terminal_k0`` the open-loop equality.
    """

    n_intervals: int = 40
    dt_s: float = 540.0
    n_los: int = 2
    dv_max_m_s: tuple[float, float, float] = (0.1, 0.1, 0.1)
    gamma_rho: float = 1e6
    gamma_rhodot: float = 0.0
    p: float = 0.95
    alpha_thesis_rounding: bool = True
    rho_f_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    backend: str = "daqp"
    hard_terminal_k0: bool = True
    dv_cost_unit_m_s: float = 1e-3
    """Unit of the impulses in the cost ``sum dV^T dV`` against ``gamma_rho |rho - rho_f|^2``
    with ``rho`` in m (notes 9.7 [AMB]: the thesis does not give the units of its weights).
    ``1.0`` is SI; the default ``1e-3`` (mm/s) because in SI the condensed Hessian has a
    condition number ~1e14 and DAQP returned points violating the rows (measured)."""
    tightening: str = "thesis"
    """``"thesis"`` (sum of per-disturbance worst cases, (4.26) corrected) or ``"gaussian"``
    (exact single-row quantile), see :func:`~proxops.control.chance.tightening.los_tightening`."""
    eliminate_fixed: bool = True
    """Solve the soft program without the variables that are zero at its optimum whatever
    the state and estimate: those with no LOS row, no Hessian coupling and no gradient term
    (cost ``r z_i^2``, 0 inside the box). With ``gamma_rhodot = 0`` that is the braking impulse
    at the horizon's end ``dV_{k+N}``, which moves only the final sample's velocity (the LOS
    rows act on positions): 120 instead of 123 variables, the same minimizer
    (docs/BENCHMARKS.md). ``False``: the full program."""
    warm_start: str = "previous-step"
    """DAQP's starting working set at step ``k``: ``"previous-step"``, the optimal working set
    of step ``k - 1`` as it is (the same constraint indices, i.e. the same places in the
    horizon); ``"shifted"``, that set moved one interval forward (impulse ``i`` -> ``i - 1``,
    sample ``s`` -> ``s - n_los``, i.e. the same absolute times); ``"workspace"``, whatever
    step ``k``'s own workspace last held (the previous run's solve of the same step in a
    campaign, empty in the first). Measured in the closed loop (robust, 120 plans): 47.6 /
    70.5 / 98.4 active-set iterations per plan (docs/BENCHMARKS.md)."""
    warm_start_mirror: bool = True
    """With ``warm_start`` ``"previous-step"`` or ``"shifted"``: mirror step ``k - 1``'s
    working set through the LOS cone's ``y <-> z`` symmetry (the rows of face ``j`` moved to
    its mirror face, the same samples) when that matches better the faces the terminal
    penalty will pin the final sample on. Those faces are predicted before the solve, exactly
    and cheaply: the active faces of the Euclidean projection of ``rho_f`` onto the tightened
    polyhedron ``{rho : A rho <= b_s}`` of the final sample (its tightening is known before
    the solve). The tightening at the horizon's end is ~1 km, so the terminal samples sit on a
    ridge of two opposite faces, and the pair (the ``y`` or the ``z`` faces) flips between
    steps with the covariance estimate: step ``k - 1``'s set is then a poor start (100-320
    iterations, the p90 of the robust step). The mirrored start has the same minimizer (a
    warm start only). No effect if the cone has no ``y <-> z`` symmetry (docs/BENCHMARKS.md)."""

    def __post_init__(self) -> None:
        if self.warm_start not in ("previous-step", "shifted", "workspace"):
            raise InputError("warm_start", self.warm_start,
                             "must be previous-step, shifted or workspace")
        if not isinstance(self.warm_start_mirror, bool):
            raise InputError("warm_start_mirror", self.warm_start_mirror,
                             "must be true or false")
        for name in ("n_intervals", "n_los"):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise InputError(name, v, "must be an integer >= 1")
        require_positive("dt_s", self.dt_s)
        if len(self.dv_max_m_s) != 3 or min(self.dv_max_m_s) <= 0:
            raise InputError("dv_max_m_s", self.dv_max_m_s, "must be 3 numbers > 0")
        if self.gamma_rho < 0 or self.gamma_rhodot < 0:
            raise InputError("gamma_rho", (self.gamma_rho, self.gamma_rhodot), "must be >= 0")
        chi2_level(self.p)  # validates p in (0, 1)
        if self.tightening not in ("thesis", "gaussian"):
            raise InputError("tightening", self.tightening, "must be thesis or gaussian")


@dataclass
class _StepData:
    F: np.ndarray        # (nS, 6, 6)
    G: np.ndarray        # (nS*6, 3(N+1)) impulse -> sample state [m per m/s]
    Gdx: np.ndarray      # (nS, 6, 6) summed disturbance blocks (constant mean)
    rows: np.ndarray     # (nS, N+1, 5, 6) A_LOS Phi(t_s, t_i)
    mask: np.ndarray     # (nS, N+1)
    term_idx: np.ndarray  # sample indices with a terminal weight
    backends: dict
    compact: CompactRows | None = None  # the active rows of the tightening
    term_G: np.ndarray | None = None    # G rows of the weighted terminal components


class ImpulsiveChanceMpc:
    """Robust (or nominal) impulsive MPC on a precomputed LVLH STM table.

    The table must start at ``t_0`` of the manoeuvre with step ``dt / n_los`` and hold at least
    ``2 N n_los`` steps.
    """

    def __init__(self, table: RelativeStmTable, settings: ImpulsiveMpcSettings,
                 cone: LosCone) -> None:
        s = settings
        self.settings = s
        self.cone = cone
        self.table = table
        need = 2 * s.n_intervals * s.n_los
        if table.step_stm.shape[0] < need - s.n_los:
            raise InputError("table", table.step_stm.shape[0],
                             f"needs >= {need - s.n_los} steps of dt/n_los")
        if abs(table.h - s.dt_s / s.n_los) > 1e-9 * s.dt_s:
            raise InputError("table.h", table.h, f"must equal dt/n_los = {s.dt_s / s.n_los}")
        self.alpha = s.alpha
        self._steps: dict[int, _StepData] = {}
        self._ws: tuple[int, np.ndarray] | None = None  # (k, optimal working set of step k)
        self.A = cone.A
        self.b = cone.b
        self._mirror = _cone_mirror(cone.A, cone.b)
        self._mirror_inv = None if self._mirror is None else np.argsort(self._mirror)
        self._proj = _projection_tables(cone.A[:, :3])
        # per-step constants of _vectors
        self._b_tiled = np.tile(self.b, self.n_samples)
        self._x_f = s.x_f
        self._tw = self._terminal_weights()
        self._lower = np.full(self._b_tiled.size, -np.inf)  # the LOS rows' lower bounds
        self._lower.setflags(write=False)

    # --- offline data ---------------------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        return self.settings.n_intervals * self.settings.n_los

    def step_data(self, k: int) -> _StepData:
        """Prediction blocks and QP matrices of step ``k`` (built once, then cached)."""
        if k in self._steps:
            return self._steps[k]
        s = self.settings
        N, nl = s.n_intervals, s.n_los
        nS = N * nl
        P = self.table.cumulative(k * nl, nS)
        Pinv = np.linalg.inv(P[::nl])  # (N+1, 6, 6), nodes t_{k+i}
        Phi = np.einsum("sab,ibc->siac", P[1:], Pinv)  # Phi(t_s, t_{k+i})
        j = np.arange(nS) // nl + 1  # interval of each sample
        mask = np.arange(N + 1)[None, :] <= (j[:, None] - 1)
        mask[-1, N] = True  # the final sample is after the braking impulse
        Phi *= mask[:, :, None, None]
        Phi[-1, N] = np.eye(6)  # Phi(t_{k+N}, t_{k+N}), exactly (not P P^-1 in rounding)
        G = np.ascontiguousarray(Phi[:, :, :, 3:6].transpose(0, 2, 1, 3).reshape(nS * 6,
                                                                              3 * (N + 1)))
        Gdx = Phi.sum(axis=1)
        rows = np.einsum("ra,siab->sirb", self.A, Phi)
        node = np.arange(1, N + 1) * nl - 1
        term_idx = node[k + np.arange(1, N + 1) >= N] if k > 0 else np.array([nS - 1])
        data = _StepData(P[1:], G, Gdx, rows, mask, term_idx, {},
                         CompactRows(rows, mask, compiled=True))
        comp, _w = self._terminal_weights()
        data.term_G = G[(6 * term_idx[:, None] + comp[None, :]).ravel()]
        self._steps[k] = data
        return data

    def _terminal_weights(self) -> tuple[np.ndarray, np.ndarray]:
        s = self.settings
        w = np.sqrt(np.array([s.gamma_rho] * 3 + [s.gamma_rhodot] * 3))
        comp = np.flatnonzero(w > 0)
        return comp, w[comp]

    def _backend(self, k: int, kind: str):
        """Solver workspace of step ``k``.

        ``soft``: the terminal penalty condensed into the Hessian ``2 (I + sum G^T Q G)``.
        With ``gamma_rho = 1e6`` in SI its condition number is ~1e14 (measured); DAQP solves
        it when the terminal point is reachable but, when the tightening makes it unreachable,
        returned "optimal" points violating the rows by metres, so :meth:`plan` checks every
        solution against the rows and records a violating one as a failed solve. (A sparse
        form with the terminal errors as variables made DAQP, Clarabel and OSQP all fail on
        the same problem: iteration limit / insufficient progress.)
        ``hard``: ``x(t_N) = x_f`` as equality rows (k = 0, thesis (4.44)).
        """
        d = self.step_data(k)
        if kind in d.backends:
            return d.backends[kind]
        s = self.settings
        N = s.n_intervals
        nv = 3 * (N + 1)
        C_los = _SV * np.einsum("ra,sab->srb", self.A,
                                d.G.reshape(-1, 6, nv)).reshape(-1, nv)
        ub = np.tile(np.asarray(s.dv_max_m_s, float) / _SV, N + 1)
        if kind == "hard":
            E = _SV * d.G[-6:]
            scale = np.linalg.norm(E, axis=1)
            C = np.vstack([C_los, E / scale[:, None]])
            H = 2.0 * np.eye(nv)
            extra = 0
        else:
            H = self._soft_hessian(k)
            C, scale, extra = C_los, None, 0
        keep = None
        if kind == "soft" and s.eliminate_fixed:
            keep = self._free_variables(H, C, d.term_G)
            if keep.size == nv:
                keep = None
        C_full = C
        if keep is not None:
            H, C, ub = H[np.ix_(keep, keep)], C[:, keep], ub[keep]
        be = make_backend(s.backend, H, np.ascontiguousarray(C), -ub, ub)
        be.rows_matrix = C
        be.rows_full = C_full
        be.keep = keep
        d.backends[kind] = (be, scale, extra)
        return d.backends[kind]

    @staticmethod
    def _free_variables(H: np.ndarray, C: np.ndarray, term_G: np.ndarray) -> np.ndarray:
        """Indices of the variables kept by :attr:`ImpulsiveMpcSettings.eliminate_fixed`.

        A variable ``i`` whose column of the rows ``C`` and of the terminal-gradient map
        ``term_G`` is zero and whose Hessian row is zero off the diagonal enters the program
        only as ``H_ii z_i^2 / 2`` with the box ``|z_i| <= ub_i``: its optimal value is 0 for
        every state and estimate, so dropping it leaves the other variables' minimizer
        unchanged (the objective separates).
        """
        off = H - np.diag(np.diag(H))
        fixed = ~(C != 0).any(axis=0) & ~(off != 0).any(axis=0) & ~(term_G != 0).any(axis=0)
        return np.flatnonzero(~fixed)

    def prepare(self, steps: range | None = None) -> float:
        """Build the data and solver workspaces of the given steps (all by default), and load
        the compiled kernels of :meth:`plan` (numba's cache load, ~5 ms each, would otherwise
        fall in the first plans: measured, docs/BENCHMARKS.md run 9); returns the time it
        took [s]."""
        w0 = time.perf_counter()
        ks = list(steps if steps is not None else range(self.settings.n_intervals))
        for k in ks:
            self._backend(k, "soft")
            if k == 0 and self.settings.hard_terminal_k0:
                self._backend(0, "hard")
        if ks:
            s = self.settings
            self._vectors(ks[0], np.zeros(6), None, None, "soft", None, 0)
            self.step_data(ks[0]).compact.tightening(np.eye(6), self.alpha, s.tightening, s.p)
            self._final_faces(self.b)
        return time.perf_counter() - w0

    # --- online ---------------------------------------------------------------------------------
    def predict_mean(self, k: int, x: np.ndarray, dv: np.ndarray, mean: np.ndarray) -> np.ndarray:
        """Predicted mean state at every LOS sample, (n_samples, 6)."""
        d = self.step_data(k)
        c = d.F @ x + d.Gdx @ mean
        return c + (d.G @ np.ravel(dv)).reshape(-1, 6)

    def predict_next_node(self, k: int, x: np.ndarray, dv_k: np.ndarray) -> np.ndarray:
        """Nominal state at ``t_{k+1}`` (pre-impulse) from ``x`` at ``t_k`` with the impulse
        ``dv_k``, no disturbance term (thesis (4.48))."""
        d = self.step_data(k)
        s = self.settings.n_los - 1
        return d.F[s] @ x + d.G[6 * s:6 * s + 6, 0:3] @ np.asarray(dv_k, float)

    def qp_data(self, k: int, x: np.ndarray, mean: np.ndarray | None = None,
                cov: np.ndarray | None = None, kind: str = "soft") -> dict[str, np.ndarray]:
        """The QP of step ``k`` as arrays (for cross-checks and the cvxpy baseline):
        ``min 1/2 z'Hz + f'z, lb <= z[:nb] <= ub, lower <= C z <= upper`` with ``z`` the
        impulses in mm/s (the full program, before :attr:`ImpulsiveMpcSettings.
        eliminate_fixed`)."""
        be, scale, extra = self._backend(k, kind)
        f, lower, upper = self._vectors(k, x, mean, cov, kind, scale, extra)
        s = self.settings
        ub = np.tile(np.asarray(s.dv_max_m_s, float) / _SV, s.n_intervals + 1)
        H = 2.0 * np.eye(ub.size) if kind == "hard" else self._soft_hessian(k)
        return {"H": H, "f": f, "C": be.rows_full, "lower": lower, "upper": upper,
                "lb": -ub, "ub": ub}

    def _soft_hessian(self, k: int) -> np.ndarray:
        d = self.step_data(k)
        s = self.settings
        comp, w = self._terminal_weights()
        nv = 3 * (s.n_intervals + 1)
        H = (_SV / s.dv_cost_unit_m_s) ** 2 * np.eye(nv)
        for si in d.term_idx:
            Gs = _SV * d.G[6 * si + comp]
            H += (w[:, None] * Gs).T @ (w[:, None] * Gs)
        return 2.0 * H

    def _vectors(self, k, x, mean, cov, kind, scale, extra, with_c=False):
        """``(f, lower, upper)`` of step ``k`` (solver units); with ``with_c`` also ``c``, the
        free response at the samples (4.38), ``(n_samples, 6)``."""
        s = self.settings
        N = s.n_intervals
        d = self.step_data(k)
        # contiguous float arrays: the kernels' one compiled signature
        mean = np.zeros(6) if mean is None else np.ascontiguousarray(mean, dtype=float)
        bt = _EMPTY
        if cov is not None:
            cov = np.asarray(cov, float)
            if cov.any():
                bt = d.compact.tightening(cov, self.alpha, s.tightening, s.p).ravel()
        comp, w = self._tw
        c, upper, r = _step_vectors(d.F, d.Gdx, np.ascontiguousarray(x, dtype=float), mean, self.A,
                                    self._b_tiled, bt, d.term_idx, comp, w**2, self._x_f)
        f = np.zeros(3 * (N + 1) + extra)
        if kind == "hard":
            eq = (self._x_f - c[-1]) / scale
            out = (f, np.concatenate([np.full(upper.size, -np.inf), eq]),
                   np.concatenate([upper, eq]))
        else:
            # gradient of the gated terminal penalty: 2 sum_s G_s^T Q (c_s - x_f), one product
            f[:3 * (N + 1)] += 2.0 * _SV * (d.term_G.T @ r)
            out = (f, self._lower, upper)
        return (*out, c) if with_c else out

    def _warm_working_set(self, k: int) -> np.ndarray | None:
        """The working set step ``k`` starts from (``None``: the workspace's own; see
        :attr:`ImpulsiveMpcSettings.warm_start`): step ``k - 1``'s optimal one, as it is or
        moved one interval forward, if step ``k - 1`` was the last one solved (DAQP only).
        Indexed as the full program: the ``3 (N + 1)`` impulse bounds, then the LOS rows."""
        s = self.settings
        if s.warm_start == "workspace" or s.backend != "daqp" or self._ws is None \
                or self._ws[0] != k - 1:
            return None
        old = self._ws[1]
        if s.warm_start == "previous-step":
            return old.copy()
        nv, nr = old.size - 5 * self.n_samples, 5 * s.n_los  # variables; LOS rows/interval
        new = np.zeros_like(old)
        new[:nv - 3] = old[3:nv]              # impulse i of step k = impulse i + 1 of k - 1
        new[nv:old.size - nr] = old[nv + nr:]  # sample s of step k = sample s + n_los
        return new

    def _final_faces(self, g: np.ndarray, hint: np.ndarray | None = None) -> np.ndarray:
        """The faces active at the projection of ``rho_f`` onto ``{rho : A rho <= g}`` (the
        final sample's tightened cone), a boolean mask; none if ``rho_f`` is inside. The
        face set ``hint`` is checked first (one KKT test; the projection is unique, so a set
        whose KKT point is primal and dual feasible is an answer), then every set
        (:func:`_projection_set`, compiled)."""
        A3T, LQ, masks, _index = self._proj
        m = g.size
        h = np.zeros(m, bool) if hint is None else np.asarray(hint, bool)
        i = _projection_set(A3T, LQ, masks, self._x_f[:3], np.asarray(g, float), h)
        return masks[i] if i >= 0 else np.zeros(m, bool)

    def _mirrored(self, warm: np.ndarray, b_final: np.ndarray) -> np.ndarray:
        """``warm`` or its ``y <-> z`` mirror image, whichever has more of the predicted final
        faces (:meth:`_final_faces`) in its final-sample rows (:attr:`ImpulsiveMpcSettings.
        warm_start_mirror`); ``b_final`` the final sample's tightened row bounds."""
        inv = self._mirror_inv  # face m[j] of the mirrored set is face j of the set
        nv = warm.size - 5 * self.n_samples
        rows = warm[nv:].reshape(self.n_samples, 5)
        act = rows[-1] != 0
        pred = self._final_faces(b_final, act)
        if not pred.any():
            return warm
        if int((act[inv] & pred).sum()) <= int((act & pred).sum()):
            return warm
        out = warm.copy()
        out[nv:] = rows[:, inv].ravel()
        return out

    def plan(self, k: int, x: np.ndarray, mean: np.ndarray | None = None,
             cov: np.ndarray | None = None) -> ChancePlan:
        """Solve the program of step ``k`` from the measured state ``x`` (pre-impulse) with the
        disturbance estimate ``(mean, cov)`` (``None``: zero, the non-robust baseline)."""
        w0 = time.perf_counter()
        s = self.settings
        N = s.n_intervals
        d = self.step_data(k)
        kinds = ["hard", "soft"] if (k == 0 and s.hard_terminal_k0) else ["soft"]
        res = None
        kind = kinds[0]
        warm = self._warm_working_set(k)
        self._ws = None
        attempts: list[str] = []
        nvf = 3 * (N + 1)
        c = None  # predicted mean at the samples without control (4.38), from _vectors
        gz = None
        for kind in kinds:
            be, scale, extra = self._backend(k, kind)
            f, lower, up, c = self._vectors(k, x, mean, cov, kind, scale, extra, with_c=True)
            keep = getattr(be, "keep", None)
            if keep is not None:
                f = f[keep]
            if warm is not None and kind == "soft":
                if s.warm_start_mirror and self._mirror is not None:
                    warm = self._mirrored(warm, up[-5:] + self.A @ c[-1])
                sense = warm if keep is None else np.concatenate([warm[keep], warm[nvf:]])
                res = be.solve(f, lower, up, sense=sense)
                if res.status == "overdetermined_initial_set":  # the start, not the program
                    attempts.append(res.status)
                    res = be.solve(f, lower, up)  # the failed solve reset the workspace
            else:
                res = be.solve(f, lower, up)
            if res.ok:
                if keep is not None:  # the eliminated variables are zero (_free_variables)
                    z = np.zeros(nvf)
                    z[keep] = res.z
                else:
                    z = res.z
                # the control's part of the predicted mean, G_dV dV_S [m, m/s] (4.38), and
                # (the soft program's Hessian is ill conditioned, gamma_rho = 1e6) the check
                # of the returned point against the rows, A G z <= b_t - A c: a violating
                # point is rejected (A G z from the prediction: the same rows as C z)
                gz = (d.G @ (z[:nvf] * _SV)).reshape(-1, 6)
                viol = (float(np.max((gz @ self.A.T).ravel() - up)) if kind == "soft"
                        else 0.0)
                if viol > 1e-6 * (1.0 + float(np.max(np.abs(up)))):
                    attempts.append(f"rejected_{res.status}")
                    res = type(res)(None, False, f"inaccurate (rows violated by {viol:.3g} m)",
                                    res.iterations, res.solve_time)
                    gz = None
                    continue
                attempts.append(res.status)
                last = getattr(be, "last_sense", None)
                if last is not None:  # kept in the full program's indexing
                    full = np.zeros(nvf + 5 * self.n_samples, dtype=last.dtype)
                    full[nvf:] = last[f.size:f.size + 5 * self.n_samples]
                    if keep is None:
                        full[:nvf] = last[:nvf]
                    else:
                        full[keep] = last[:keep.size]
                    self._ws = (k, full)
                if keep is not None:
                    res = type(res)(z, res.ok, res.status, res.iterations, res.solve_time)
                break
            attempts.append(res.status)
        dv = None if not res.ok else res.z[:3 * (N + 1)].reshape(N + 1, 3) * _SV
        pred = None if dv is None else c + gz
        return ChancePlan(k, dv, res.ok, res.status, res.solve_time,
                       time.perf_counter() - w0 - res.solve_time, kind, pred, res.iterations,
                       tuple(attempts))
