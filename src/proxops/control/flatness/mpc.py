"""Linearized flatness MPC: the QP in the increments (thesis Sec. 3.4, Algorithm 1).

At step k (k = 1..N-1) the plan is shifted to the window ``[t_k, t_{k+N}]`` (Algorithm 1
steps 9-10: the previous impulses and node attitudes, a zero impulse and ``sigma_f`` at rest
appended at ``t_{k+N}``; the spline refitted with (3.39), its start rows holding the measured
``sigma_dot``, ``sigma_ddot``, the notes' "cleaner alternative" of Sec. 10), linearized
(thesis (3.40)-(3.44): ``x_S = F x_k + Gamma (d + dd/ddV xi + dd/dc Dc)``, the cross term
``xi Dc`` dropped; ``H``, ``Hdot`` to first order in ``Dc``) and the QP (3.45)-(3.50) is
solved for ``(xi, Dc)``:

    min  sum xi + sum_s h(t_s - t_N) (x_s - x_f)' Q_xf (x_s - x_f)
         + gamma_sigma sum_i h(t_i - t_N) |sigma_i - sigma_f|^2
         + gamma_sigma_dot sum_i h(t_i - t_N) |sigma_dot_i|^2
    s.t. LOS on every sample, 0 <= dV + xi <= dV_max, |H + L_H Dc| <= H_max,
         |Hdot + L_Hdot Dc| <= Hdot_max, the spline pinned to the measured sigma, sigma_dot,
         sigma_ddot at t_k, and the trust region |xi| <= xi_max, |Dc| <= Dc_max.

``Q_xf = blkdiag(gamma_rho I, gamma_rho_dot I)`` ([FIX]: the second block is gamma_rho_dot),
``h`` the Heaviside step with ``h(0) = 1`` applied per LOS sample ([AMBIG] of notes 9.2, its
recommended reading; samples at nodes are post-impulse states). The trust region is not given
in the thesis ([AMBIG] 9.1): ``xi_max = dV_max`` and ``Dc_max = 0.1`` by default.

The QP matrices change at every step (the linearization point moves), so they are rebuilt
each step and handed to a backend of :mod:`proxops.control.qp_backends`; a failed solve keeps
the shifted plan unchanged (reported, never raised). The default DAQP route
(:meth:`FlatnessMpc._solve_daqp`) solves the same QP faster, exactly: the idle thrusters'
increments fixed first and the result accepted by the full QP's KKT test, DAQP given the
least-distance form built by LAPACK/BLAS on one thread, and a warm-start working set guessed
from the previous step (docs/BENCHMARKS.md).
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from dataclasses import dataclass

import numpy as np
from scipy import linalg, sparse
from scipy.linalg import blas, lapack

from proxops.control.flatness.model import PlanModel
from proxops.control.flatness.problem import RendezvousProblem
from proxops.control.flatness.warm_start import Plan
from proxops.control.qp_backends import BackendResult, DaqpBackend, make_backend
from proxops.validation import InputError, require_positive

__all__ = ["FlatnessMpc", "MpcSettings", "MpcStep"]

try:  # optional: without it BLAS keeps its default threads (correct, slower under load)
    from threadpoolctl import ThreadpoolController as _Pools
except ImportError:  # pragma: no cover
    _Pools = None
_POOLS = None


def _one_blas_thread():
    """Context limiting BLAS to one thread (threadpoolctl), or a no-op without it."""
    global _POOLS
    if _Pools is None:
        return contextlib.nullcontext()
    if _POOLS is None:
        _POOLS = _Pools()
    return _POOLS.limit(limits=1, user_api="blas")

_DAQP_INF = 1e30  # DAQP's infinity
_ACTIVE, _LOWER = 1, 2  # DAQP's sense bits (DAQP_ACTIVE, DAQP_LOWER)
_KEY = 10**12  # row-key stride per row kind (bounds xi, LOS, wheels, pinning, curvature)
_EARLY_NODES = 3  # nodes whose idle thrusters are freed when the reduced QP is infeasible
_ROUNDS_CAPPED = 6  # reduction rounds with free_per_round > 0 (3 without), then the full QP
# reduced-gradient tolerance of the reduction's KKT test, x (1 + |f|_inf). Measured on the 19
# recorded cargo QPs (examples/rendezvous_qp_replay.py --kkt-tol, docs/BENCHMARKS.md): 1e-7
# accepted points up to 2.3e-5 (relative) above the full QP's optimum on this flat objective;
# 1e-9 returns the full QP's optimum on every step, and with free_per_round = 15 at no extra
# CPU (with all failing variables freed at once it cost two full-QP fallbacks, 34 ms)
_KKT_TOL = 1e-9


@dataclass(frozen=True)
class MpcSettings:
    """Tuning of the QP (thesis Sec. 3.5.1 weights; trust region chosen here)."""

    gamma_rho: float = 10.0
    gamma_rho_dot: float = 5.0
    gamma_sigma: float = 2.0
    gamma_sigma_dot: float = 1.0
    xi_max_fraction: float = 1.0
    """``xi_max = xi_max_fraction * dV_max_p``."""
    dc_max: float = 0.1
    """Trust region on the MRP control points."""
    backend: str = "daqp"
    """QP backend of :mod:`proxops.control.qp_backends` (chosen by measurement,
    docs/BENCHMARKS.md)."""
    regularization: float = 1e-3
    """``rho`` added to the Hessian's diagonal (the terminal costs leave it singular; DAQP
    needs it positive definite, and fails to converge below ~1e-3 (measured) because the
    terminal weights put ~1e7 on the diagonal). A 0.1 m/s increment costs 1e-5 against its
    0.1 m/s of fuel."""
    warm_start: bool = True
    """With the DAQP backend: start each step's dual active-set solve from a guessed working
    set, the rows active in the previous step's solution, shifted onto the new window (rows
    matched by their absolute sample time, node and thruster), and the lower bounds of the
    thrusters the reference leaves off (:meth:`FlatnessMpc._solve_daqp`); ``False``: cold
    start. The QP is strictly convex (``regularization``), so both give the same optimum to
    the solver's tolerance."""
    daqp_form: str = "ldp"
    """How the DAQP backend receives the QP (both exact): ``ldp`` (default): the Cholesky
    factor ``H = R' R`` and ``C R^-1``, ``R^-1`` are formed here by LAPACK/BLAS (one thread)
    and DAQP solves the least-distance problem in ``u = R z`` (identity Hessian, every row
    general), which is what DAQP would otherwise build itself in its plain C loops;
    ``daqp``: DAQP's own setup on ``(H, C)`` with simple bounds (measured slower, and more
    active-set iterations from the same warm start, docs/BENCHMARKS.md)."""
    fix_idle_thrusters: bool = True
    """With the DAQP backend: solve first with the increments of the thrusters the reference
    leaves off fixed at their bound 0 (a smaller QP), and accept it only if the full QP's KKT
    conditions hold (every fixed bound's multiplier has the right sign; exact, see
    :meth:`FlatnessMpc._solve_daqp`); otherwise free the failing ones and re-solve."""
    free_per_round: int = 15
    """With ``fix_idle_thrusters``: at most this many of the fixed variables that fail the KKT
    test are freed per round, those with the most negative reduced gradient (partial
    pricing, as in an active-set method); 0: all of them at once (the fifth session's rule).
    Exact either way (the KKT test decides). Measured on the cargo's recorded steps: the
    first KKT test fails on up to ~90 idle thrusters of which the optimum fires a handful, so
    freeing them all doubles the reduced QP (98 -> 188 variables) for nothing; with 15 the
    slowest step went from 20.4 to 14.3 ms CPU (examples/rendezvous_qp_replay.py) and the
    bench's from 14.5 to 11.9 ms (docs/BENCHMARKS.md, sixth session)."""
    ldp_update: bool = True
    """With ``daqp_form = "ldp"`` and the reduction: a round that frees variables extends the
    previous round's factor ``R``, ``R^-1``, ``C R^-1`` by the new variables' block
    (a bordered Cholesky update, ``O(n^2 a)`` for ``a`` new variables) instead of refactoring
    the reduced QP from scratch (``O(n^3 + m n^2)``); ``False``: refactor every round."""
    jit_wheels: bool = False
    """Build the plan model with the wheel function compiled to C (``PlanModel(jit=True)``:
    the same expressions, ~2 ms less per step on the cargo; ~1.3 s of compilation when the
    controller is built, and a C compiler needed)."""
    fallback: str | None = "clarabel"
    """Backend tried when the first one fails (``None``: none)."""
    reference_start: str = "measured"
    """Where the shifted reference spline starts (Algorithm 1 step 10, [AMBIG] of notes 10):
    ``measured`` (default): the refit's start rows hold the measured ``sigma``, ``sigma_dot``,
    ``sigma_ddot``, so the pinning equalities are met at ``Dc = 0`` and the trust region is
    centred on a plan consistent with the measured attitude; ``plan``: the previous plan's
    ``sigma(t_k)`` (the thesis's literal shift) with the measured rates; the QP is then
    infeasible whenever the truth attitude has drifted from the plan by more than ``dc_max``
    (measured: 22 of the 24 cargo failures, docs/RESULTS.md)."""

    terminal_state: str = "post_impulse"
    """Which state the terminal cost sees at an LOS sample that falls on a node ([AMBIG] of
    notes 9.2): ``post_impulse`` (default, the notes' recommendation: the state after that
    node's impulse, as the LOS rows and the NLP's terminal condition) or ``pre_impulse``
    (the state before it: the sample at t_N then penalizes the velocity left for the final
    braking impulse, which pushes the braking earlier; the LOS rows are unchanged, position
    being continuous across an impulse)."""

    los_margin_m: float = 0.0
    """Back-off [m] of the four side planes of the cone in the QP only (not in the thesis,
    which has none: default 0). The plan rides the cone face (an active constraint, zero
    margin), so any thruster mishap on the interval's impulse takes the truth outside until
    the next node; a back-off of the order of ``|dV error| * dt`` keeps it inside
    (docs/RESULTS.md). Must stay below the tail's margin at ``x_f``."""

    terminal_cost_at: str = "los_samples"
    """Where the terminal state cost ``h (x - x_f)' Q_xf (x - x_f)`` is summed ([AMBIG] of
    notes 9.2: ``Q_Sxf`` has N+1 per-node blocks, ``x_S`` is stacked per LOS sample):
    ``los_samples`` (default, the notes' recommended reading: every LOS sample at or after
    t_N, n_LOS per interval) or ``nodes`` (the notes' alternative: the samples on the nodes
    only, one per interval like the attitude costs, which halves the state cost's weight
    against the attitude's for n_LOS = 2)."""

    heaviside_zero: float = 1.0
    """``h(0)``, the weight of the terminal-cost terms at exactly ``t_N`` (the node and its LOS
    sample; [AMBIG] of notes 9.2): 1 (default, the notes' reading), 0.5 (the half-maximum
    convention) or 0 (only the terms after ``t_N``, in the window's tail, are weighted)."""

    los_backoff_level: float = 0.0
    """Execution-error back-off of the cone rows (not in the thesis; 0 with
    ``los_backoff_misalignment_deg = 0``: off, the default): the bound ``eps_max`` on the
    thrusters' multiplicative level error |eps| that the cone rows are made robust to, each
    sample against the impulse that starts its interval (:meth:`FlatnessMpc._execution_backoff`,
    ``los_backoff_scope``). The scenario file derives it from the mishap model (``[mpc]
    los_backoff_sigmas``), and the NLP then plans with the same back-off."""
    los_backoff_misalignment_deg: float = 0.0
    """The bound ``theta_max`` [deg] on the rotation angle of the array misalignment ``dR``
    assumed by the execution-error back-off (< 90)."""
    los_backoff_scope: str = "all_intervals"
    """Which cone rows the execution-error back-off tightens: ``all_intervals`` (default):
    the samples of every interval j against the impulse of its own node j (the one impulse
    a sample's state carries uncorrected once that node is reached under full-state
    feedback), so the whole plan keeps the margin its own execution will need;
    ``first_interval``: only the first interval's samples against the impulse fired now
    (measured costlier: the rest of the plan rides the cone face, docs/RESULTS.md)."""

    los_intersample_margin: bool = False
    """Tighten the cone rows by the curvature of the plan's arcs between the cone instants
    (not in the thesis; off by default): a row ``a' rho(t_s) <= b`` also gets the row
    ``a' rho(t_s) - (h^2/8) a' rho''(tau) <= b`` (with the execution-error back-off when
    that is on), ``tau`` the end of the two arcs adjacent to t_s where the reference's
    ``-a' rho''`` is largest, added where that value is positive (interpolation bound (*) of
    :meth:`RendezvousProblem.intersample_maps`). Both are linear in the increments; the
    sample's own row stays, so the row bound is ``(h^2/8) max(0, -a' rho'')`` and a plan that
    meets the rows keeps its linearized arcs inside the cone between the samples, to the
    choice of ``tau`` on the reference (tests/test_rendezvous_closed_loop.py checks the arcs
    densely). The NLP's own switch is the scenario's ``[planner] nlp_intersample_margin``
    (measured: the QP rows alone on the back-off NLP plan left no exit in 100 cargo runs;
    the NLP with them found a plan at +3.2% dV on which 15 of 100 runs had QP failures,
    docs/RESULTS.md)."""

    terminal_attitude: str = "cost"
    """How the QP treats the final attitude: ``cost`` (default, the thesis's (3.45)-(3.50):
    only the Heaviside-weighted attitude terms); ``pinned`` (not in the thesis): also the
    equality ``sigma(t_N) = sigma_f`` on the window node at t_N in every QP, the NLP's
    terminal condition carried into the loop, so the final braking impulse at t_N is fired
    at ``sigma_f`` and never by a body turned to spend less fuel on it; ``at_rest``: also
    ``sigma_dot(t_N) = 0`` (the NLP's clamped end, whose end control points all equal
    ``sigma_f``). Linear in ``Dc``; hard rows like the pinning at t_k (the recovery does not
    soften them). Measured (docs/RESULTS.md, ninth session): the cargo's terminal attitude
    error follows the impulse fired at t_N (the QP turns the body by ~90 deg per m/s of it)."""

    refit_end_slope: str = "free"
    """The shifted reference's slope at t_N (Algorithm 1 step 10): ``free`` (default, the
    thesis's (3.39): the refit interpolates the node attitudes, so once t_N is an interior
    node of the window the interpolant gives it a slope, 0.37 / 0.56 deg/s on the cargo /
    lightweight NLP plans, docs/RESULTS.md ninth session); ``clamped`` (not in the thesis):
    the refit also keeps ``sigma_dot(t_N) = 0``, the NLP's clamped end (3.9), in place of the
    interpolation row of the node after t_N (:meth:`RendezvousProblem.fit_control_points`,
    ``rest_node``). The QP still decides the increments; :meth:`FlatnessMpc.shift` then needs
    the step ``k``."""

    los_samples_qp: int = 0
    """LOS samples per interval in the QP's cone rows only (0, default: the planner's
    ``n_los``, the thesis's (3.18)). The cone is imposed at ``t_{j-1} + l dt / n`` (l = 1..n);
    a multiple of ``n_los`` keeps the thesis's instants and adds the ones between them
    (e.g. 4: the midpoints), against the truth's exits between the samples. The terminal
    costs keep the planner's samples (the same cost); rows that the trust region cannot
    activate are dropped, as for the others."""

    infeasible_recovery: str = "soft_los"
    """What a step does when its QP fails (after ``fallback``): ``soft_los`` (default) re-solves
    the same QP once with the cone rows softened, ``A x_s <= b + s``, ``s >= 0`` at the cost
    ``los_slack_weight * sum s`` (an exact L1 penalty: a feasible QP gives the same optimum,
    an infeasible one the plan of least weighted cone violation; recorded as a recovery,
    ``qp_recoveries``), and if that fails too, once more with the wheel rows softened as well
    (``soft_wheels``: the pinning and the bounds stay hard); ``none``: the shifted plan is
    flown unchanged (the recorded failure of the issue's rule, also what happens when the
    recovery fails). Not in the thesis
    (measured: one lightweight realization whose step-7 cone row 517 s ahead was infeasible
    inside the trust region flew 13 steps open loop and missed by 30 m; with the recovery one
    softened step, then feasible QPs, 0.40 m; docs/RESULTS.md)."""
    los_slack_weight: float = 1e3
    """Cost per metre of cone violation in the ``soft_los`` recovery [(m/s) / m]: the fuel
    cost is 1 per m/s, so 1e3 makes a millimetre of violation cost as much as 1 m/s."""

    def __post_init__(self) -> None:
        if self.infeasible_recovery not in ("none", "soft_los"):
            raise InputError("infeasible_recovery", self.infeasible_recovery,
                             "must be 'none' or 'soft_los'")
        n = self.los_samples_qp
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 0:
            raise InputError("los_samples_qp", n, "must be an integer >= 0 (0: planner.n_los)")
        if not (np.isfinite(self.los_margin_m) and self.los_margin_m >= 0.0):
            raise InputError("los_margin_m", self.los_margin_m, "must be finite and >= 0")
        if not (np.isfinite(self.los_backoff_level) and 0.0 <= self.los_backoff_level < 1.0):
            raise InputError("los_backoff_level", self.los_backoff_level,
                             "must lie in [0, 1) (a bound on the relative level error)")
        th = self.los_backoff_misalignment_deg
        if not (np.isfinite(th) and 0.0 <= th < 90.0):
            raise InputError("los_backoff_misalignment_deg", th, "must lie in [0, 90) deg")
        if not (np.isfinite(self.heaviside_zero) and 0.0 <= self.heaviside_zero <= 1.0):
            raise InputError("heaviside_zero", self.heaviside_zero, "must lie in [0, 1]")
        if self.los_backoff_scope not in ("all_intervals", "first_interval"):
            raise InputError("los_backoff_scope", self.los_backoff_scope,
                             "must be 'all_intervals' or 'first_interval'")
        for name in ("gamma_rho", "gamma_rho_dot", "gamma_sigma", "gamma_sigma_dot",
                     "xi_max_fraction", "dc_max", "los_slack_weight"):
            require_positive(name, getattr(self, name))
        if self.refit_end_slope not in ("free", "clamped"):
            raise InputError("refit_end_slope", self.refit_end_slope,
                             "must be 'free' or 'clamped'")
        if self.terminal_attitude not in ("cost", "pinned", "at_rest"):
            raise InputError("terminal_attitude", self.terminal_attitude,
                             "must be 'cost', 'pinned' or 'at_rest'")
        if self.terminal_cost_at not in ("los_samples", "nodes"):
            raise InputError("terminal_cost_at", self.terminal_cost_at,
                             "must be 'los_samples' or 'nodes'")
        if self.terminal_state not in ("post_impulse", "pre_impulse"):
            raise InputError("terminal_state", self.terminal_state,
                             "must be 'post_impulse' or 'pre_impulse'")
        q = self.free_per_round
        if isinstance(q, bool) or not isinstance(q, int | np.integer) or q < 0:
            raise InputError("free_per_round", q, "must be an integer >= 0 (0: all at once)")
        if self.daqp_form not in ("ldp", "daqp"):
            raise InputError("daqp_form", self.daqp_form, "must be 'ldp' or 'daqp'")
        if self.reference_start not in ("measured", "plan"):
            raise InputError("reference_start", self.reference_start,
                             "must be 'measured' or 'plan'")


@dataclass(frozen=True)
class MpcStep:
    """Outcome of one MPC step."""

    plan: Plan
    ok: bool
    status: str
    build_s: float
    solve_s: float
    iterations: int


class FlatnessMpc:
    """The on-board QP controller of Algorithm 1 (module docstring)."""

    def __init__(self, problem: RendezvousProblem, settings: MpcSettings | None = None,
                 model: PlanModel | None = None) -> None:
        self.problem = problem
        self.settings = settings or MpcSettings()
        self.model = model or PlanModel(problem, jit=self.settings.jit_wheels)
        p = problem
        B = p.basis
        self._K0 = B["node"]
        self._K1 = B["node_d"]
        self._K0_sparse_t = sparse.csr_matrix(self._K0.T)
        # the cone rows' own sampling (MpcSettings.los_samples_qp): a copy of the problem with
        # that n_los, used for the LOS maps only (its windows are cached separately)
        n_q = self.settings.los_samples_qp
        self._los_problem = (p if n_q in (0, p.n_los)
                             else dataclasses.replace(p, n_los=int(n_q)))
        start = np.zeros(1)
        sp = p.spline
        self._start = np.vstack([sp.basis(start, 0), sp.basis(start, 1), sp.basis(start, 2)])
        S = p.N * self._los_problem.n_los
        b = p.los.b.copy()
        b[:4] -= self.settings.los_margin_m  # side planes only; x >= 0 keeps its own value
        side = float(p.los.margins(p.xf[:3])[0, :4].min())
        if self.settings.los_margin_m >= side:
            raise InputError("los_margin_m", self.settings.los_margin_m,
                             f"must be < {side:g} m, the final position's distance to the "
                             "cone's side planes")
        self._b_s = np.tile(b, S)
        self._warm: tuple[int, np.ndarray, np.ndarray] | None = None
        self._row_keys = np.zeros(0, np.int64)
        self._factors: dict = {}

    # --- plan shifting ------------------------------------------------------------------------
    def shift(self, plan: Plan, sigma_rates: tuple[np.ndarray, np.ndarray],
              sigma: np.ndarray | None = None, k: int | None = None) -> Plan:
        """Reference plan on the next window (Algorithm 1 steps 9-10) from the plan of the
        current window; the refit's start rows take the measured ``(sigma_dot, sigma_ddot)``
        and, with ``reference_start = "measured"`` and ``sigma`` given, the measured
        ``sigma`` as the start node. ``k``: the step of the new window (needed with
        ``refit_end_slope = "clamped"``, which rests the refit at its node t_N when that is
        interior, 1 <= k <= N - 1)."""
        p = self.problem
        rest = None
        if self.settings.refit_end_slope == "clamped":
            if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 1:
                raise InputError("k", k, "must be the new window's step (an integer >= 1) "
                                 "with refit_end_slope = 'clamped'")
            rest = int(p.N - k) if k < p.N else None  # t_N is the window's node N - k
        dv = np.zeros_like(plan.dv)
        dv[:, :-1] = plan.dv[:, 1:]
        sig = np.empty((p.N + 1, 3))
        sig[:-1] = (self._K0 @ plan.c)[1:]
        sig[-1] = p.sigmaf
        if sigma is not None and self.settings.reference_start == "measured":
            sig[0] = sigma
        return Plan(dv, p.fit_control_points(sig, sigma_rates, rest_node=rest))

    # --- one QP ----------------------------------------------------------------------------------
    def step(self, k: int, x_k: np.ndarray, attitude: tuple[np.ndarray, np.ndarray, np.ndarray],
             reference: Plan) -> MpcStep:
        """Solve the step-k QP around ``reference`` (already on the window of step k) with the
        measured pre-impulse state ``x_k`` and attitude ``(sigma, sigma_dot, sigma_ddot)``."""
        if not 0 <= k < self.problem.N:
            raise InputError("k", k, f"must lie in [0, {self.problem.N - 1}]")
        # one BLAS thread: OpenBLAS's threads on these small products cost 10-50x their
        # arithmetic on a loaded machine (measured: a 285 x 285 Cholesky 0.8 ms CPU with one
        # thread, 43 ms with two under load, docs/BENCHMARKS.md)
        with _one_blas_thread():
            return self._step(k, x_k, attitude, reference)

    def _step(self, k: int, x_k: np.ndarray, attitude, reference: Plan) -> MpcStep:
        t0 = time.perf_counter()
        H, f, C, lo, up, lb, ub = self.build(k, x_k, attitude, reference)
        # diagonal (Jacobi) scaling z = D zs: the terminal weights put ~1e7 on some diagonal
        # entries and the regularization 1e-3 on others; DAQP fails to converge on the
        # unscaled QP and converges in tens of iterations on the scaled one (measured,
        # docs/BENCHMARKS.md)
        dsc = 1.0 / np.sqrt(np.diag(H))
        Hs = H * dsc[:, None] * dsc[None, :]
        Cs = C * dsc[None, :]
        build_s = time.perf_counter() - t0
        if self.settings.backend == "daqp":
            res = self._solve_daqp(k, Hs, f * dsc, Cs, lo, up, lb / dsc, ub / dsc)
        else:
            res = make_backend(self.settings.backend, Hs, Cs, lb / dsc, ub / dsc).solve(
                f * dsc, lo, up)
        if not res.ok and self.settings.fallback:
            first = res.status
            res = make_backend(self.settings.fallback, Hs, Cs, lb / dsc, ub / dsc).solve(
                f * dsc, lo, up)
            res = type(res)(res.z, res.ok, f"{first}->{self.settings.fallback}:{res.status}",
                            res.iterations, res.solve_time)
        if not res.ok and self.settings.infeasible_recovery == "soft_los":
            first = res.status
            res = self._solve_soft_los(Hs, f * dsc, Cs, lo, up, lb / dsc, ub / dsc)
            res = type(res)(res.z, res.ok, f"{first}->soft_los:{res.status}", res.iterations,
                            res.solve_time)
            if not res.ok:
                # second stage: the wheel rows softened too (the measured attitude, pinned, can
                # already imply a wheel momentum or torque past its limit one or two wheel
                # instants after t_k: measured on a non-spanning cargo variant, docs/RESULTS.md;
                # the truth then saturates the wheels, as it would anyway)
                first = res.status
                res = self._solve_soft_los(Hs, f * dsc, Cs, lo, up, lb / dsc, ub / dsc,
                                           wheels=True)
                res = type(res)(res.z, res.ok, f"{first}->soft_wheels:{res.status}",
                                res.iterations, res.solve_time)
        if res.ok:
            res = type(res)(res.z * dsc, True, res.status, res.iterations, res.solve_time)
        solve_s = time.perf_counter() - t0 - build_s
        if not res.ok:
            return MpcStep(reference, False, res.status, build_s, solve_s, res.iterations)
        p = self.problem
        nT, N, nc = p.vehicle.thrusters.n, p.N, p.n_coeffs
        nxi = nT * (N + 1)
        xi = res.z[:nxi].reshape(N + 1, nT).T
        dc = res.z[nxi:].reshape(3, nc).T
        dv = np.clip(reference.dv + xi, 0.0, p.vehicle.thrusters.dv_max[:, None])
        return MpcStep(Plan(dv, reference.c + dc), True, res.status, build_s, solve_s,
                       res.iterations)

    def _solve_daqp(self, k: int, H: np.ndarray, f: np.ndarray, C: np.ndarray,
                    lo: np.ndarray, up: np.ndarray, lb: np.ndarray, ub: np.ndarray
                    ) -> BackendResult:
        """DAQP on the step's QP (one setup per solve: the QP changes every step).

        With ``warm_start`` the dual active-set iteration starts from a guessed working set
        (DAQP's ``sense`` bits, as its own ``dual_start`` sets them): the rows whose shifted
        previous dual is nonzero (rows matched by the keys :meth:`build` records) and the lower
        bound ``xi >= -dV_ref = 0`` of every thruster the reference leaves off (most of them:
        the impulses are sparse, and the appended node has no previous dual). A wrong guess
        costs iterations, never the optimum (the QP is strictly convex).

        With ``fix_idle_thrusters`` the increments of the thrusters the reference leaves off
        are first fixed at their bound 0 and the smaller QP is solved; the result is the full
        QP's optimum exactly when every fixed variable's reduced gradient
        ``(H z + f + C' lambda)_j`` is >= 0 (its bound multiplier has the right sign: the KKT
        conditions of the full convex QP hold). Variables that fail the test are freed (at most
        ``free_per_round`` of them per round, the most negative first) and the QP re-solved
        (at most ``_ROUNDS_CAPPED`` rounds, 3 with ``free_per_round = 0``, then the full QP);
        with ``ldp_update`` each round extends the previous round's least-distance factor
        (:meth:`_ldp_factor`). A failed solve is repeated cold, then on the full QP."""
        n = H.shape[0]
        nxi = self.problem.vehicle.thrusters.n * (self.problem.N + 1)
        keys = self._row_keys
        lam0 = None
        prev = self._warm
        if self.settings.warm_start and prev is not None and prev[0] < k:
            pk, pl = prev[1], prev[2]
            i = np.minimum(np.searchsorted(pk, keys), pk.size - 1)
            lam0 = np.where((pk[i] == keys) & (keys >= 0), pl[i], 0.0)
        idle = np.zeros(n, bool)
        idle[:nxi] = lb[:nxi] == 0.0  # scaled lb = -dV_ref / d = 0: the thruster is off
        t0 = time.perf_counter()
        its = 0
        out = None
        if self.settings.fix_idle_thrusters and idle.any():
            # all idle thrusters (measured: fixing only those whose shifted multiplier says
            # "active" takes more iterations than the occasional second round)
            fixed = idle.copy()
            guess = lam0
            # if the reduced QP is infeasible (a cone row needs a thruster the reference leaves
            # off), the idle thrusters of the first _EARLY_NODES nodes are freed once before
            # the full QP is tried: the QP's optimum used 3 idle thrusters, at nodes 0 and 2,
            # in the measured case (cargo step 3: 30 -> 17 ms CPU, docs/BENCHMARKS.md); the
            # KKT test then decides as for any round
            early = idle & (np.arange(n) < _EARLY_NODES * self.problem.vehicle.thrusters.n)
            rescued = False
            q = self.settings.free_per_round
            rounds = _ROUNDS_CAPPED if q else 3
            # the reduced QP's variables in factor order: each round appends the ones it
            # frees, so that the previous round's factor extends (_ldp_factor)
            order = np.zeros(0, np.intp)
            fac = None
            nonzero = C != 0.0  # the rows' sparsity (one pass; the rounds index it)
            zero_ok = (lo <= 0.0) & (up >= 0.0)
            for rnd in range(rounds):
                free = ~fixed
                live = nonzero[:, free].any(axis=1)
                dead = ~live & ~zero_ok
                if dead.any():
                    # rows of fixed variables only, violated at 0 (e.g. the cone row half an
                    # interval ahead when the reference fires nothing at node 0: it sees only
                    # node 0's idle thrusters, and the truth has drifted across the plane):
                    # free the fixed variables those rows contain (measured: cargo step 7 of
                    # the bench's loop went to the full QP, 28 ms CPU, docs/BENCHMARKS.md)
                    fixed &= ~nonzero[dead].any(axis=0)
                    free = ~fixed
                    live = nonzero[:, free].any(axis=1)
                    if not np.all(zero_ok[~live]):
                        break  # still violated at 0 with every variable in them free: full QP
                new = free.copy()
                new[order] = False
                order = np.concatenate([order, np.flatnonzero(new)])
                nf = order.size
                ldp = None
                if self.settings.daqp_form == "ldp":
                    fac = self._ldp_factor(H, C, order, fac if self.settings.ldp_update
                                           else None)
                    if fac is not None:
                        ldp = (fac[1], fac[2][live])
                sub_guess = None if guess is None else np.concatenate(
                    [guess[:n][order], guess[n:][live]])
                # with the factor formed, DAQP needs neither the reduced H nor C (sizes only)
                Hr = H[np.ix_(order, order)] if ldp is None else np.empty((nf, 0))
                Cr = C[np.ix_(live, order)] if ldp is None else np.empty((0, nf))
                r = self._daqp(Hr, f[order], Cr, lo[live], up[live], lb[order], ub[order],
                               sub_guess, idle[order] & (guess is None), ldp)
                its += r[3]
                if r[2] <= 0:
                    if rescued or not (early & fixed).any():
                        break
                    rescued = True
                    fixed &= ~early
                    continue
                zf, lam_sub = r[0], r[1]
                lam_rows = np.zeros(C.shape[0])
                lam_rows[live] = lam_sub[nf:]
                # KKT test of the full QP: the fixed variables' reduced gradients
                g = H[np.ix_(fixed, order)] @ zf + f[fixed] + (lam_rows @ C)[fixed]
                bad = g < -_KKT_TOL * (1.0 + np.abs(f).max())
                lam = np.zeros(n + C.shape[0])
                lam[order] = lam_sub[:nf]
                lam[:n][fixed] = -g  # lower-bound multipliers (DAQP's sign)
                lam[n:] = lam_rows
                if not bad.any():
                    z = np.zeros(n)
                    z[order] = zf
                    out = (z, lam, r[2])
                    break
                freed = np.flatnonzero(fixed)[bad]
                if q and freed.size > q and rnd < rounds - 2:
                    # partial pricing: the q most negative reduced gradients (the variables
                    # scaled to a unit Hessian diagonal, so the gradients compare); the last
                    # round before the final solve frees every failing one
                    freed = freed[np.argsort(g[bad], kind="stable")[:q]]
                fixed[freed] = False
                lam[:n][~fixed & idle] = np.minimum(lam[:n][~fixed & idle], 0.0)
                # the freed variables start on their lower bound too (a wrong-sign guess that
                # the dual active-set iteration drops): most of them stay at 0, and each one
                # left out of the guess would cost an iteration to add back (measured on the
                # cargo's slowest steps: 221 -> 43 and 246 -> 148 iterations, docs/BENCHMARKS.md)
                lam[freed] = -1.0
                lam[np.flatnonzero(fixed)] = 0.0
                guess = lam  # the next round starts from this round's working set
        if out is None:
            r = self._daqp(H, f, C, lo, up, lb, ub, lam0, idle)
            its += r[3]
            out = (r[0], r[1], r[2])
        dt = time.perf_counter() - t0
        z, lam, flag = out
        ok = flag > 0
        if ok:
            order = np.argsort(keys)
            self._warm = (k, keys[order], np.asarray(lam, float)[order])
        else:
            self._warm = None
        return BackendResult(np.asarray(z) if ok else None, ok,
                             DaqpBackend._FLAGS.get(flag, str(flag)), its, dt)

    def _solve_soft_los(self, H: np.ndarray, f: np.ndarray, C: np.ndarray, lo: np.ndarray,
                        up: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                        wheels: bool = False) -> BackendResult:
        """The step's QP with its cone rows softened (``infeasible_recovery = "soft_los"``):
        variables ``[z, s]``, rows ``C_los z - s <= up_los`` (the first ``_n_los_rows`` rows),
        ``s >= 0``, cost ``+ w sum s + rho/2 |s|^2`` (``rho`` the regularization, which DAQP
        needs positive definite; ``w`` = ``los_slack_weight``); the other rows stay hard. The
        bounds contain 0 and the pinning is met at ``Dc = 0``. With ``wheels`` the wheel rows
        (the next ``_n_rw_rows``) are softened the same way, one slack ``t >= 0`` per row on
        both sides (``lo - t <= C_rw z <= up + t``, the same weight per N m s or N m), and
        only the pinning and the bounds stay hard, so that QP is always feasible. Solved by
        the shared DAQP backend; returns ``z`` only."""
        st = self.settings
        n, m = H.shape[0], self._n_los_rows
        r = self._n_rw_rows if wheels else 0
        ns = m + r
        Hs = np.zeros((n + ns, n + ns))
        Hs[:n, :n] = H
        Hs[n:, n:] = st.regularization * np.eye(ns)
        # rows: the cone rows (minus their slack), the wheel rows twice when softened (upper
        # side minus, lower side plus the same slack), the rest unchanged
        rest = np.arange(m + r, C.shape[0])
        Cs = np.zeros((m + 2 * r + rest.size, n + ns))
        Cs[:m, :n] = C[:m]
        Cs[:m, n:n + m] = -np.eye(m)
        los = np.full(m, -np.inf)
        lo_s, up_s = [los], [up[:m]]
        if r:
            rw = slice(m, m + r)
            Cs[m:m + r, :n] = C[rw]
            Cs[m:m + r, n + m:] = -np.eye(r)
            Cs[m + r:m + 2 * r, :n] = C[rw]
            Cs[m + r:m + 2 * r, n + m:] = np.eye(r)
            lo_s += [np.full(r, -np.inf), lo[rw]]
            up_s += [up[rw], np.full(r, np.inf)]
        Cs[m + 2 * r:, :n] = C[rest]
        lo_s.append(lo[rest])
        up_s.append(up[rest])
        fs = np.concatenate([f, np.full(ns, st.los_slack_weight)])
        lbs = np.concatenate([lb, np.zeros(ns)])
        ubs = np.concatenate([ub, np.full(ns, np.inf)])
        self._warm = None
        try:
            backend = make_backend("daqp", Hs, Cs, lbs, ubs)
            res = backend.solve(fs, np.concatenate(lo_s), np.concatenate(up_s))
        except InputError as exc:  # DAQP rejected the problem at setup
            return BackendResult(None, False, f"setup:{exc.rule}", 0, 0.0)
        # DAQP's "optimal_inexact" (flag 4) may return a point outside the hard rows: only a
        # point within 1e-6 (relative to the rows' scale) of them is a recovery (measured: an
        # infeasible wheel row gave such a point with the cone rows alone softened)
        viol = float(getattr(backend, "last_violation", 0.0) or 0.0)
        if res.ok and viol > 1e-6 * (1.0 + float(np.abs(Cs).max())):
            return BackendResult(None, False, f"{res.status}(violation {viol:.2g})",
                                 res.iterations, res.solve_time)
        return type(res)(res.z[:n] if res.ok else None, res.ok, res.status, res.iterations,
                         res.solve_time)

    def _daqp(self, H: np.ndarray, f: np.ndarray, C: np.ndarray, lo: np.ndarray,
              up: np.ndarray, lb: np.ndarray, ub: np.ndarray, lam0: np.ndarray | None,
              idle: np.ndarray, ldp: tuple[np.ndarray, np.ndarray] | None = None
              ) -> tuple[np.ndarray | None, np.ndarray | None, int, int]:
        """One DAQP setup and solve, warm (``lam0``: the guessed duals of the bounds and rows;
        ``idle``: variables whose lower bound is guessed active) then, if that fails, cold.
        ``ldp``: ``(R^-1, C R^-1)`` of this ``H`` and ``C`` already formed (least-distance
        form, :meth:`_ldp_factor`). Returns ``(z, lambda, exit flag, iterations)``."""
        import daqp

        bu = np.minimum(np.concatenate([ub, up]), _DAQP_INF)
        bl = np.maximum(np.concatenate([lb, lo]), -_DAQP_INF)
        cold = np.zeros(bu.size, dtype=np.int32)
        starts = [cold]
        if self.settings.warm_start:
            warm = cold.copy()
            if lam0 is not None:
                warm[lam0 > 1e-12] = _ACTIVE  # DAQP's daqp_dual_init_active
                warm[lam0 < -1e-12] = _ACTIVE | _LOWER
            warm[np.flatnonzero(idle)] = _ACTIVE | _LOWER
            warm[bl == bu] = 0  # equalities: DAQP makes them active and immutable itself
            starts = [warm, cold]
        R = None
        if ldp is not None:
            Ri, X = ldp
            n = H.shape[0]
            A = np.empty((n + X.shape[0], n))
            A[:n] = Ri
            A[n:] = X
            data = (np.eye(n), Ri.T @ f, A)
        elif self.settings.daqp_form == "ldp":
            # least-distance form (Arnstrom et al. 2022, Sec. 2): u = R z + R^-T f with
            # H = R' R turns min 1/2 z'Hz + f'z into min 1/2 |u|^2 - const; the bounds become
            # the rows R^-1 u, the constraints C R^-1 u (DAQP's own transformation, done
            # here by LAPACK/BLAS)
            try:
                R = linalg.cholesky(H, lower=False, check_finite=False)
            except linalg.LinAlgError:
                R = None
            if R is not None:  # R^-1 by LAPACK's triangular inverse (n^3/3 flops)
                Ri, info = lapack.dtrtri(R, lower=0)
                R = R if info == 0 else None
        if ldp is None and R is not None:
            n = H.shape[0]
            A = np.empty((n + C.shape[0], n))
            A[:n] = Ri
            A[n:] = blas.dtrmm(1.0, Ri, C, side=1, lower=0)  # C R^-1, triangular product
            data = (np.eye(n), Ri.T @ f, A)
        elif ldp is None:
            Ri, data = None, (H, f, C)
        its, flag = 0, -1
        for sense in starts:
            model = daqp.Model()
            model.settings = {"primal_tol": 1e-8, "iter_limit": 1000}
            setup = model.setup(*data, bu, bl, sense.copy())
            flag = int(setup[0] if isinstance(setup, tuple) else setup)
            if flag < 0:  # rejected at setup (e.g. a guessed working set DAQP cannot use)
                continue
            z, _, flag, info = model.solve()
            its += int(info.get("iterations", 0))
            if flag > 0:
                break
        if flag <= 0:
            return None, None, flag, its
        z = np.asarray(z, float)
        if Ri is not None:
            z = Ri @ z
        return z, np.asarray(info["lam"], float), flag, its

    @staticmethod
    def _ldp_factor(H: np.ndarray, C: np.ndarray, order: np.ndarray,
                    prev: tuple[np.ndarray, np.ndarray, np.ndarray] | None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``(order, R^-1, C[:, order] R^-1)`` with ``R' R = H[order, order]`` (``R`` upper
        triangular; every row of ``C``), or ``None`` if ``H`` is not numerically positive
        definite there. With ``prev`` the factor of a leading part of ``order``, only the new
        variables' block is computed (bordered Cholesky): with ``H = [[H11, H12], [H21,
        H22]]``, ``R12 = R1^-T H12``, ``R22' R22 = H22 - R12' R12`` and

            R^-1 = [[R1^-1, -R1^-1 R12 R22^-1], [0, R22^-1]],
            C R^-1 = [C1 R1^-1, (C2 - (C1 R1^-1) R12) R22^-1],

        ``O(n^2 a + m n a)`` flops for ``a`` new variables against ``O(n^3 + m n^2)``."""
        n1 = 0 if prev is None else prev[0].size
        if prev is not None and not (order.size >= n1 and np.array_equal(order[:n1], prev[0])):
            prev, n1 = None, 0
        if prev is not None and order.size == n1:
            return prev
        if prev is None:
            try:
                R = linalg.cholesky(H[np.ix_(order, order)], lower=False, check_finite=False)
            except linalg.LinAlgError:
                return None
            Ri, info = lapack.dtrtri(R, lower=0)
            if info != 0:
                return None
            return order, Ri, blas.dtrmm(1.0, Ri, C[:, order], side=1, lower=0)
        _, Ri1, X1 = prev
        a = order[n1:]
        R12 = Ri1.T @ H[np.ix_(prev[0], a)]  # R1^-T H12
        try:
            R22 = linalg.cholesky(H[np.ix_(a, a)] - R12.T @ R12, lower=False,
                                  check_finite=False)
        except linalg.LinAlgError:
            return FlatnessMpc._ldp_factor(H, C, order, None)
        Ri22, info = lapack.dtrtri(R22, lower=0)
        if info != 0:
            return FlatnessMpc._ldp_factor(H, C, order, None)
        n = order.size
        Ri = np.zeros((n, n))
        Ri[:n1, :n1] = Ri1
        Ri[:n1, n1:] = -(Ri1 @ R12) @ Ri22
        Ri[n1:, n1:] = Ri22
        X = np.empty((C.shape[0], n))
        X[:, :n1] = X1
        X[:, n1:] = (C[:, a] - X1 @ R12) @ Ri22
        return order, Ri, X

    def _heaviside(self, times: np.ndarray) -> np.ndarray:
        """``h(t - t_N)`` at ``times``: 1 after t_N, ``heaviside_zero`` at t_N, 0 before."""
        tN = self.problem.N * self.problem.dt
        tol = 1e-9 * self.problem.dt
        return np.where(times > tN + tol, 1.0,
                        np.where(times >= tN - tol, self.settings.heaviside_zero, 0.0))

    def build(self, k: int, x_k: np.ndarray, attitude, reference: Plan):
        """QP data ``(H, f, C, lower, upper, lb, ub)`` in the backends' form, variables
        ``z = [vec(xi), vec(Dc)]`` (column-major, as the CasADi Jacobians)."""
        p, st = self.problem, self.settings
        nT, N, nc = p.vehicle.thrusters.n, p.N, p.n_coeffs
        nxi = nT * (N + 1)
        lin = self._linearize(k, x_k, reference)
        win = lin["win"]
        # terminal costs: Heaviside weights per LOS sample and per node (h(0): heaviside_zero)
        hn = self._heaviside(win.nodes)
        rows, q_x, Gam_t = self._terminal_gamma(k)
        Ju, Js = lin["Ju"], lin["Js"]
        e_x = win.F[rows] @ x_k + Gam_t @ lin["d"] - np.tile(p.xf, rows.size // 6)
        # G_t' Q G_t with G_t = Gamma_t Jz (thesis (3.42)-(3.45)) as Jz' P Jz, P = 2 Gamma_t' Q
        # Gamma_t (3(N+1) square, constant per window, cached): two block-wise chains
        # through Jz's per-node blocks instead of a dense (6 n_t, nz)' (6 n_t, nz) product
        # (exact; tests/test_rendezvous_closed_loop.py checks it against the dense product)
        P = self._terminal_gamma(k, with_p=True)[3]
        Hq = self._chain(self._chain(P, Ju, Js).T, Ju, Js)
        f = self._chain((2.0 * (Gam_t.T @ (q_x * e_x)))[None, :], Ju, Js)[0]
        f[:nxi] += 1.0
        # attitude costs on the node values sigma_i, sigma_dot_i (Dc enters linearly)
        K0, K1 = self._K0, self._K1
        KK = K0.T @ (K0 * (st.gamma_sigma * hn)[:, None]) + K1.T @ (
            K1 * (st.gamma_sigma_dot * hn)[:, None])
        sig_err = K0 @ reference.c - p.sigmaf[None, :]
        sd_ref = K1 @ reference.c
        for a in range(3):
            sl = slice(nxi + a * nc, nxi + (a + 1) * nc)
            Hq[sl, sl] += 2.0 * KK
            f[sl] += 2.0 * (K0.T @ (st.gamma_sigma * hn * sig_err[:, a])
                            + K1.T @ (st.gamma_sigma_dot * hn * sd_ref[:, a]))
        Hq = 0.5 * (Hq + Hq.T)
        Hq[np.diag_indices_from(Hq)] += st.regularization
        C, lo, up, lb, ub = self._constraints(k, attitude, reference, lin)
        return Hq, f, C, lo, up, lb, ub

    def _cost_factors(self, k: int) -> tuple[np.ndarray, ...]:
        """Per-window constant factors of the terminal costs (cached): the terminal rows of
        the LOS-sample states, ``V`` (r, 3(N+1)) with ``V' V = 2 Gamma_t' Q Gamma_t`` and ``U``
        (r_a, n_c) with ``U' U = 2 (K0' W_s K0 + K1' W_sd K1)`` (the Heaviside weights of
        step k, module docstring), both of full row rank (eigen-decompositions)."""
        key = ("factors", k)
        if key in self._factors:
            return self._factors[key]
        st = self.settings
        win = self.problem.window(k)
        hn = self._heaviside(win.nodes)
        rows, q, Gt = self._terminal_gamma(k)

        def root(P: np.ndarray) -> np.ndarray:
            # P = V' V, V = Lambda^(1/2) E' over the eigenvalues above the round-off level
            lam, E = np.linalg.eigh(0.5 * (P + P.T))
            keep = lam > 1e-13 * max(float(lam.max()), 1e-300)
            return np.sqrt(lam[keep])[:, None] * E[:, keep].T

        V = root(2.0 * Gt.T @ (Gt * q[:, None]))
        K0, K1 = self._K0, self._K1
        U = root(2.0 * (K0.T @ (K0 * (st.gamma_sigma * hn)[:, None])
                        + K1.T @ (K1 * (st.gamma_sigma_dot * hn)[:, None])))
        self._factors[key] = (rows, q, V, U)
        return self._factors[key]

    def build_lifted(self, k: int, x_k: np.ndarray, attitude, reference: Plan):
        """The QP of :meth:`build` in the exact lifted form with a diagonal Hessian.

        :meth:`build`'s Hessian is ``rho I + L' L`` with ``L = [V Jz; I_3 (x) U]`` (thesis
        (3.45): the terminal costs are ``|L z|^2`` up to the linear term; ``Jz = [dd/ddV,
        dd/dc]``, the factors of :meth:`_cost_factors`). With ``y = L z`` as extra variables
        and ``L z - y = 0`` as extra equality rows, the Hessian is ``diag(rho I, I)``: the same
        minimizer ``z``, but the dual active-set solver needs no Cholesky factorization and no
        ``C R^-1`` product (DAQP's diagonal path), and ``L`` has at most ``3(N+1) + 3 n_c``
        rows instead of ``H``'s dense ``nz x nz``. Returns ``(h_diag, f, C, lo, up, lb, ub,
        n_y)``: variables ``[z, y]``, ``lb``/``ub`` bound ``z`` only, the last ``n_y`` rows of
        ``C`` are the equalities."""
        p, st = self.problem, self.settings
        nT, N, nc = p.vehicle.thrusters.n, p.N, p.n_coeffs
        nxi, ndc = nT * (N + 1), 3 * nc
        nz = nxi + ndc
        lin = self._linearize(k, x_k, reference)
        Ju, Js = lin["Ju"], lin["Js"]
        rows, q, V, U = self._cost_factors(k)
        K0, K1 = self._K0, self._K1
        # L_x = V Jz node by node (Jz's blocks as in _linearize)
        V3 = V.reshape(-1, N + 1, 3)
        r, ra = V.shape[0], U.shape[0]
        ny = r + 3 * ra
        L = np.zeros((ny, nz))
        L[:r, :nxi] = np.einsum("xio,iop->xip", V3, Ju).reshape(r, nxi)
        L[:r, nxi:] = np.einsum("xia,ir->xar", np.einsum("xio,ioa->xia", V3, Js),
                                K0).reshape(r, ndc)
        for a in range(3):
            L[r + a * ra:r + (a + 1) * ra, nxi + a * nc:nxi + (a + 1) * nc] = U
        # linear term 2 Jz' Gamma_t' Q e_x (as build's 2 Gx_t' Q e_x), fuel, attitude
        Gam_t = self._terminal_gamma(k)[2]
        e_x = p.window(k).F[rows] @ x_k + Gam_t @ lin["d"] - np.tile(p.xf, rows.size // 6)
        g = (2.0 * (Gam_t.T @ (q * e_x))).reshape(N + 1, 3)
        f = np.empty(nz)
        f[:nxi] = np.einsum("io,iop->ip", g, Ju).ravel() + 1.0
        f[nxi:] = (K0.T @ np.einsum("io,ioa->ia", g, Js)).T.ravel()
        hn = self._heaviside(p.window(k).nodes)
        sig_err = K0 @ reference.c - p.sigmaf[None, :]
        sd_ref = K1 @ reference.c
        f[nxi:] += 2.0 * (K0.T @ (st.gamma_sigma * hn[:, None] * sig_err)
                          + K1.T @ (st.gamma_sigma_dot * hn[:, None] * sd_ref)).T.ravel()
        C, lo, up, lb, ub = self._constraints(k, attitude, reference, lin)
        Cl = np.zeros((C.shape[0] + ny, nz + ny))
        Cl[:C.shape[0], :nz] = C
        Cl[C.shape[0]:, :nz] = L
        Cl[C.shape[0]:, nz:] = -np.eye(ny)
        zero = np.zeros(ny)
        self._row_keys = np.concatenate([self._row_keys, np.full(ny, -1, np.int64)])
        h = np.concatenate([np.full(nz, st.regularization), np.ones(ny)])
        return (h, np.concatenate([f, zero]), Cl, np.concatenate([lo, zero]),
                np.concatenate([up, zero]), lb, ub, ny)

    def _linearize(self, k: int, x_k: np.ndarray, reference: Plan) -> dict:
        """The plan's impulses ``d`` with their per-node Jacobian blocks (thesis (3.41)), the
        wheel profiles with ``L_H``, ``L_Hdot`` (3.44), and the LOS rows ``A x_S`` linearized
        (3.42)-(3.43): ``A x_S = A F x_k + A Gamma (d + Jz z)``."""
        p, m = self.problem, self.model
        win = p.window(k)
        d, Ju, Js = m.impulse_blocks(reference.dv, reference.c)
        Hrw, Hd, LH, LHd = m.wheels(reference.c, win.omega_li, win.omega_li_dot)
        AF, AG = self._los_maps(k)
        # A Gamma Jz from the per-node blocks (_chain): dd/ddV is block diagonal and dd/dc =
        # Js (x) K, so (A Gamma)'s (5S, N+1, 3) blocks contract with them node by node (no
        # dense (3(N+1), nz) Jacobians, no multithreaded BLAS calls on small matrices:
        # OpenBLAS's threads cost 10-20x the arithmetic here on a loaded machine, measured,
        # docs/BENCHMARKS.md)
        out = {"win": win, "d": d, "Ju": Ju, "Js": Js, "C_los": self._chain(AG, Ju, Js),
               "Ax_ref": AF @ x_k + AG @ d, "Hrw": Hrw, "Hd": Hd, "LH": LH, "LHd": LHd}
        if self.settings.los_intersample_margin:
            # -(h^2/8) a' rho''(tau) of every row at the 4 arc ends beside its sample, on the
            # reference (RendezvousProblem.intersample_maps, bound (*)); its largest end
            QF, QG = self._intersample_maps(k)
            q_ref = QF @ x_k + QG @ d  # (5S, 4)
            end = np.argmax(q_ref, axis=1)
            r = np.flatnonzero(q_ref[np.arange(end.size), end] > 0.0)
            Gq = QG[r, end[r]]  # (m, 3(N+1))
            out.update(q_rows=r, q_ref=q_ref[r, end[r]], C_q=self._chain(Gq, Ju, Js))
        return out

    def _intersample_maps(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """``(A Fq, A Gq)`` of the cone rows (5S, 4, 6) and (5S, 4, 3(N+1)) (cached)."""
        key = ("intersample", k)
        if key not in self._factors:
            Fq, Gq = self._los_problem.intersample_maps(k)
            A = self.problem.los.A[:, :3]
            S = Fq.shape[0]
            QF = np.einsum("ka,seab->skeb", A, Fq).reshape(5 * S, 4, 6)
            QG = np.einsum("ka,seab->skeb", A, Gq).reshape(5 * S, 4, -1)
            self._factors[key] = (QF, QG)
        return self._factors[key]

    def _los_maps(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """``(A_S F, A_S Gamma)`` of window k with ``A_S = I_S (x) A`` (cached)."""
        key = ("los", k)
        if key not in self._factors:
            win = self._los_problem.window(k)
            S = win.los_times.size
            A = self.problem.los.A
            AF = np.einsum("ka,sab->skb", A, win.F.reshape(S, 6, 6)).reshape(5 * S, 6)
            AG = np.einsum("ka,saj->skj", A, win.Gamma.reshape(S, 6, -1)).reshape(5 * S, -1)
            self._factors[key] = (AF, AG)
        return self._factors[key]

    def _chain(self, G: np.ndarray, Ju: np.ndarray, Js: np.ndarray) -> np.ndarray:
        """``G [dd/ddV, dd/dc]`` for rows ``G`` (r, 3(N+1)) acting on the impulses: node by node
        (batched 3-column products), the spline's node basis applied as a sparse matrix
        (each node sees ``degree`` control points; measured 15x faster than ``einsum``)."""
        p = self.problem
        N, nT, nc = p.N, p.vehicle.thrusters.n, p.n_coeffs
        nxi = nT * (N + 1)
        Gi = G.reshape(-1, N + 1, 3).transpose(1, 0, 2)  # (node, row, 3)
        X = Gi.shape[1]
        out = np.empty((X, nxi + 3 * nc))
        out[:, :nxi] = np.matmul(Gi, Ju).transpose(1, 0, 2).reshape(X, nxi)
        T = np.matmul(Gi, Js).reshape(N + 1, -1)  # (node, row * axis)
        out[:, nxi:] = (self._K0_sparse_t @ T).reshape(nc, X, 3).transpose(1, 2, 0).reshape(
            X, 3 * nc)
        return out

    def _terminal_gamma(self, k: int, with_p: bool = False) -> tuple[np.ndarray, ...]:
        """``(rows, q, Gamma_t)`` of the terminal state cost of step k (cached): the state
        rows of the LOS samples at or after t_N (Heaviside, h(0) = 1), their weights
        ``gamma_rho``, ``gamma_rho_dot``, and Gamma's rows there; with ``terminal_state =
        "pre_impulse"`` a sample on a node does not see that node's impulse; with ``with_p``
        also ``P = 2 Gamma_t' Q Gamma_t``."""
        key = ("terminal", k)
        if key in self._factors:
            out = self._factors[key]
            return out if with_p else out[:3]
        p, st = self.problem, self.settings
        win = p.window(k)
        tN, tol = p.N * p.dt, 1e-9 * p.dt
        idx = np.flatnonzero(win.los_times >= tN - tol)
        if st.terminal_cost_at == "nodes":  # the last sample of each interval is its node
            idx = idx[(idx + 1) % p.n_los == 0]
        rows = (idx[:, None] * 6 + np.arange(6)[None, :]).ravel()
        q = np.tile(np.r_[np.full(3, st.gamma_rho), np.full(3, st.gamma_rho_dot)], idx.size)
        q = q * np.repeat(self._heaviside(win.los_times[idx]), 6)  # h(0) at the t_N sample
        Gt = win.Gamma[rows].copy()
        if st.terminal_state == "pre_impulse":
            for j, s in enumerate(idx):
                for i in np.flatnonzero(np.abs(win.nodes - win.los_times[s]) < tol):
                    Gt[6 * j:6 * j + 6, 3 * i:3 * i + 3] = 0.0
        P = 2.0 * Gt.T @ (Gt * q[:, None])
        self._factors[key] = (rows, q, Gt, 0.5 * (P + P.T))
        return self._factors[key] if with_p else self._factors[key][:3]

    def _execution_backoff(self, k: int, lin: dict) -> tuple[np.ndarray, np.ndarray]:
        """Back-off coefficients ``c`` (r, n_T) of the first r cone rows and the node j of each
        (``los_backoff_scope``: the samples of every interval of the manoeuvre, those before
        t_N, or of the first one only):
        ``c[r, p] dV_p,j`` bounds the worst-case change of row r's ``a' rho(t_s)`` caused by
        the execution error of thruster p's impulse at node j (``t_j < t_s <= t_{j+1}``), over
        every level error ``|eps| <= eps_max`` and every misalignment rotation of angle
        ``<= theta_max`` (``los_backoff_level``, ``los_backoff_misalignment_deg``).

        The fired LVLH impulse is ``(1 + eps) dR u dV`` (``u = R(sigma_j)' w_p`` from the
        reference attitude at node j; exact at j = 0, where the spline is pinned to the
        measured sigma); its error moves the sample by ``Phi_rv(t_s, t_j) e`` (the YA block of
        ``Gamma``), so the row moves by ``g' e`` with ``g = Phi_rv' a``. With
        ``dR u - u = sin(theta) n x u + (1 - cos(theta)) (n (n.u) - u)`` (Rodrigues, axis n):

            |g'(dR u - u)| <= D = sin(theta) |P g| + (1 - cos(theta)) (|g.u| + |P g| / 2),
            |g' e| / dV <= eps |g.u| + (1 + eps) D,

        ``P = I - u u'`` (tight to first order in theta for one thruster: n normal to u and to
        ``P g``). Thrusters firing at the same node share ``dR``: their bounds add (the
        triangle inequality), so the robust row stays linear in the increments."""
        st = self.settings
        n1 = self._los_problem.n_los  # samples per interval of the cone rows
        AG = self._los_maps(k)[1]
        N = self.problem.N
        # intervals of the manoeuvre only: the window's tail after t_N (from the braking
        # impulse at t_N on, k + j >= N) holds the terminal costs, and the mission ends at t_N
        # (backing its rows off by the braking impulse's drift would forbid the braking)
        n_int = 1 if st.los_backoff_scope == "first_interval" else max(N - k, 1)
        rows = 5 * n1 * n_int
        node = np.repeat(np.arange(n_int), 5 * n1)  # the node of each row's interval
        # g[r] = a' Phi_rv(t_s, t_j): row r's columns of node j's impulse
        g = AG[:rows].reshape(rows, N + 1, 3)[np.arange(rows), node]  # (r, 3)
        U = lin["Ju"][node]  # (r, 3, n_T): u_p at node j
        gu = np.abs(np.einsum("ra,rap->rp", g, U))
        Pg = np.sqrt(np.maximum(np.sum(g * g, axis=1)[:, None] - gu * gu, 0.0))
        eps = st.los_backoff_level
        th = np.radians(st.los_backoff_misalignment_deg)
        D = np.sin(th) * Pg + (1.0 - np.cos(th)) * (gu + 0.5 * Pg)
        return eps * gu + (1.0 + eps) * D, node

    def _constraints(self, k: int, attitude, reference: Plan, lin: dict):
        """Constraint rows ``(C, lower, upper)`` and simple bounds ``(lb, ub)`` of the QP of
        step k (thesis (3.46)-(3.50)); records the rows' warm-start keys."""
        p, st = self.problem, self.settings
        nT, N, nc = p.vehicle.thrusters.n, p.N, p.n_coeffs
        nxi, ndc = nT * (N + 1), 3 * nc
        nz = nxi + ndc
        win = lin["win"]
        Hrw, Hd, LH, LHd = lin["Hrw"], lin["Hd"], lin["LH"], lin["LHd"]
        # simple bounds: thruster limits within the trust region
        dvm = np.repeat(p.vehicle.thrusters.dv_max[:, None], N + 1, 1).ravel("F")
        dv_ref = reference.dv.ravel("F")
        xi_max = st.xi_max_fraction * dvm
        lb = np.concatenate([np.maximum(-dv_ref, -xi_max), np.full(ndc, -st.dc_max)])
        ub = np.concatenate([np.minimum(dvm - dv_ref, xi_max), np.full(ndc, st.dc_max)])
        mid, rad = 0.5 * (ub + lb), 0.5 * (ub - lb)
        # LOS rows (thesis (3.4) on every sample); wheel rows (3.44). Rows that no point of
        # the trust-region box can activate are dropped (exact: the box bounds every
        # variable, so each row's range over it is known in closed form)
        C_los = lin["C_los"]
        up_los = self._b_s - lin["Ax_ref"]
        if st.los_backoff_level > 0.0 or st.los_backoff_misalignment_deg > 0.0:
            # robust rows: a sample of interval j carries the execution error of node j's
            # impulse uncorrected (until t_{j+1}): A x_s + c_s' dV_j <= b, dV_j = dV_ref,j + xi_j
            cb, node = self._execution_backoff(k, lin)
            r = cb.shape[0]
            C_los = C_los.copy()
            cols = node[:, None] * nT + np.arange(nT)[None, :]  # xi_j's columns (node-major)
            np.add.at(C_los, (np.arange(r)[:, None], cols), cb)
            up_los = up_los.copy()
            up_los[:r] -= np.einsum("rp,pr->r", cb, reference.dv[:, node])
        los_times = self._los_problem.window(k).los_times
        key_los = _KEY + (np.rint(los_times * 1e3).astype(np.int64)[:, None] * 5
                          + np.arange(5)[None, :]).ravel()
        if st.los_intersample_margin:
            # the same rows (back-off included) - (h^2/8) a' rho''(tau): bound (*) of
            # RendezvousProblem.intersample_maps, linearized as the rows themselves
            r = lin["q_rows"]
            C_los = np.vstack([C_los, C_los[r] + lin["C_q"]])
            up_los = np.concatenate([up_los, up_los[r] - lin["q_ref"]])
            key_los = np.concatenate([key_los, 3 * _KEY + key_los[r]])  # 4e12 + code
        keep = C_los @ mid + np.abs(C_los) @ rad > up_los
        C_los, up_los = C_los[keep], up_los[keep]
        key_los = key_los[keep]
        # row keys for the warm start: what each row constrains in absolute terms (node and
        # thruster, sample time and plane, wheel instant and axis), so that the next window's
        # rows find their duals; -1: no counterpart (the control points are re-fitted)
        nodes_abs = (k + np.arange(N + 1))[:, None] * nT + np.arange(nT)[None, :]
        n_inst = win.rw_times.size
        L = np.vstack([LH, LHd])
        val = np.concatenate([Hrw, Hd])
        bound = np.concatenate([np.tile(p.vehicle.wheels.h_max, n_inst),
                                np.tile(p.vehicle.wheels.hdot_max, n_inst)])
        centre = val + L @ mid[nxi:]
        reach = np.abs(L) @ rad[nxi:]
        keep = centre + reach > bound
        keep |= centre - reach < -bound
        # the wheel instant t_k itself is fixed by the pinned sigma, sigma_dot, sigma_ddot
        # (the measurement, not a decision): its rows are dropped. The truth saturates the
        # wheels, so the measured state can sit on a limit and its linearized value just
        # beyond it (measured: -500.56 against 500 N m s), which made the QP infeasible
        keep[0:3] = False
        keep[3 * n_inst:3 * n_inst + 3] = False
        inst_abs = k * p.n_rw + np.arange(n_inst)
        key_rw = 2 * _KEY + np.concatenate([
            (inst_abs[:, None] * 6 + kind * 3 + np.arange(3)[None, :]).ravel()
            for kind in (0, 1)])[keep]
        C_rw = np.zeros((int(keep.sum()), nz))
        C_rw[:, nxi:] = L[keep]
        lo_rw, up_rw = -bound[keep] - val[keep], bound[keep] - val[keep]
        # spline pinned to the measured attitude at t_k (thesis Sec. 3.4.2)
        s_meas = np.vstack(attitude)  # (3 orders, 3 components)
        C_eq = np.zeros((9, nz))
        b_eq = np.zeros(9)
        for a in range(3):
            sl = slice(nxi + a * nc, nxi + (a + 1) * nc)
            for o in range(3):
                C_eq[3 * o + a, sl] = self._start[o]
                b_eq[3 * o + a] = s_meas[o, a] - self._start[o] @ reference.c[:, a]
        key_eq = 3 * _KEY + np.arange(9)
        if st.terminal_attitude != "cost":
            # the final attitude pinned (terminal_attitude): sigma(t_N) = sigma_f on the
            # window node j = N - k, and with "at_rest" sigma_dot(t_N) = 0 (the NLP's
            # clamped end); K0[j], K1[j] are the node rows of the spline basis
            j = N - k
            orders = [(self._K0[j], p.sigmaf)]
            if st.terminal_attitude == "at_rest":
                orders.append((self._K1[j], np.zeros(3)))
            C_t = np.zeros((3 * len(orders), nz))
            b_t = np.zeros(3 * len(orders))
            for o, (row, target) in enumerate(orders):
                for a in range(3):
                    C_t[3 * o + a, nxi + a * nc:nxi + (a + 1) * nc] = row
                    b_t[3 * o + a] = target[a] - row @ reference.c[:, a]
            C_eq, b_eq = np.vstack([C_eq, C_t]), np.concatenate([b_eq, b_t])
            key_eq = 3 * _KEY + np.arange(9 + b_t.size)  # fixed meaning across steps
        self._row_keys = np.concatenate([nodes_abs.ravel(), np.full(ndc, -1, np.int64),
                                         key_los, key_rw, key_eq])
        C = np.vstack([C_los, C_rw, C_eq])
        self._n_los_rows = C_los.shape[0]
        self._n_rw_rows = C_rw.shape[0]
        lo = np.concatenate([np.full(up_los.size, -np.inf), lo_rw, b_eq])
        up = np.concatenate([up_los, up_rw, b_eq])
        return C, lo, up, lb, ub
