"""Wiring of the NRHO rendezvous: model, controller, estimator and truth as separate objects
(thesis Algorithm 2, notes Sec. 8).

* model: the 4:1 NRHO (:func:`proxops.astro.crtbp.nrho`) and the LVLH STM table over
  ``2 N`` intervals (Algorithm 2 step 2), built once per process and cached (:func:`model`);
* controller: :class:`~proxops.control.chance.ImpulsiveChanceMpc` (robust or nominal, one
  object shared by both: the nominal runs pass a zero estimate);
* estimator: :class:`~proxops.estimation.disturbance.ExpWeightedDisturbanceEstimator` fed with
  the measured disturbance (4.48);
* truth: :class:`~proxops.sim.truth.nrho.NrhoTruth` with the mishaps (2.66)-(2.67).

The loop (:func:`simulate`) measures the pre-impulse LVLH state at ``t_k`` (perfect knowledge),
updates the estimate (robust only), solves the QP, applies the first impulse through the
mishap model, propagates the truth to ``t_{k+1}`` checking the LOS cone every
``los_check_step_s``, and at ``t_N`` applies the braking impulse of the last plan (notes 8
step 9 [AMB]). An infeasible QP is recorded and the previous plan's impulse for ``t_k`` is
applied (``infeasible_action = "previous-plan"``) or none (``"zero"``), notes 11.10; with
continuous thrust also the least-violation plan (``"least-violation"``: the program with its
LOS rows relaxed uniformly by the smallest amount that makes it solve,
:meth:`~proxops.control.chance.continuous.ContinuousChanceMpc.plan_least_violation`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from proxops.astro.crtbp import nrho, relative_stm_table
from proxops.astro.crtbp.periodic import PeriodicOrbit
from proxops.astro.crtbp.relative import RelativeStmTable
from proxops.control.chance import ImpulsiveChanceMpc
from proxops.control.chance.continuous import ContinuousChanceMpc
from proxops.estimation.disturbance import ExpWeightedDisturbanceEstimator
from proxops.scenarios.nrho.config import NrhoScenario
from proxops.sim.truth.nrho import NrhoTruth, NrhoTruthParameters, apply_mishap
from proxops.validation import InputError

__all__ = ["NrhoModel", "NrhoRun", "model", "simulate"]

_CACHE: dict[Any, NrhoModel] = {}


@dataclass
class NrhoModel:
    """Everything computed once per scenario geometry (shared by all runs of a process)."""

    orbit: PeriodicOrbit
    table: RelativeStmTable
    mpc: ImpulsiveChanceMpc | ContinuousChanceMpc
    stm_s: float
    prepare_s: float


def model(sc: NrhoScenario) -> NrhoModel:
    """The cached orbit, STM table and controller of ``sc``."""
    key = (sc.actuation, sc.orbit, sc.controller)
    if key in _CACHE:
        return _CACHE[key]
    o = sc.orbit
    orbit = nrho(o.resonance, o.period_days)
    c = sc.controller
    w0 = time.perf_counter()
    nq = c.n_quad if sc.actuation == "continuous" else 1
    table = relative_stm_table(orbit, o.start_fraction() * orbit.period,
                               c.dt_s / (c.n_los * nq), 2 * c.n_intervals * c.n_los * nq,
                               j_axis=o.lvlh_j_axis)
    if sc.actuation == "continuous":
        mpc = ContinuousChanceMpc(table, sc.controller.continuous_settings(), sc.cone)
        for k in range(c.n_intervals):  # the (4.37) integrals belong to the precomputation
            mpc.step_data(k)
    else:
        mpc = ImpulsiveChanceMpc(table, sc.controller.impulsive_settings(), sc.cone)
    stm_s = time.perf_counter() - w0
    prep = mpc.prepare()
    m = NrhoModel(orbit, table, mpc, stm_s, prep)
    _CACHE[key] = m
    return m


@dataclass
class NrhoRun:
    """One closed-loop realization."""

    controller: str
    t: np.ndarray                  # fine-grid times [s]
    x: np.ndarray                  # LVLH states on the fine grid (n, 6)
    t_nodes: np.ndarray
    x_nodes: np.ndarray            # measured pre-impulse states at t_0..t_N (N+1, 6)
    dv_cmd: np.ndarray             # commanded impulses (N+1, 3) [m/s]
    dv_true: np.ndarray            # applied (with mishaps)
    est_mean: np.ndarray           # (N, 6) estimate used at step k
    est_std: np.ndarray            # (N, 6) sqrt(diag(Sigma))
    qp_ok: np.ndarray
    qp_status: list[str]
    qp_solve_s: np.ndarray
    qp_build_s: np.ndarray
    x_final: np.ndarray
    los_margin: np.ndarray         # min margin over the 5 rows on the fine grid
    metrics: dict[str, Any] = field(default_factory=dict)
    qp_attempts: list[tuple[str, ...]] = field(default_factory=list)
    """Per MPC step, the outcome of every program tried (:attr:`ChancePlan.attempts`)."""


def _mishap_draws(sc: NrhoScenario, rng: np.random.Generator, n: int) -> tuple:
    m = sc.mishaps
    if not m.enabled:
        z = np.zeros((n, 3))
        return z, np.zeros(n), z, np.zeros(3)
    bias = rng.uniform(-m.additive_bias_halfwidth_m_s, m.additive_bias_halfwidth_m_s, 3)
    k = n if m.per_impulse else 1  # draws of the additive noise (and scale error)
    km = {"same": k, "per-run": 1, "per-impulse": n}[m.misalignment_draw]
    # (2.68)-(2.70) mishaps, Tables 4.2 / 4.3: misalignment ~ N(bias, sigma^2 I) per axis
    theta = np.radians(np.asarray(m.misalignment_bias_deg)
                       + m.misalignment_sigma_deg * rng.standard_normal((km, 3)))
    eps = m.scale_error_sigma * rng.standard_normal(k)
    add = bias + m.additive_sigma_m_s * rng.standard_normal((k, 3))
    theta, eps, add = (np.repeat(a, n, axis=0) if a.shape[0] == 1 else a
                       for a in (theta, eps, add))
    return theta, eps, add, bias


class _Loop:
    """Bookkeeping shared by the impulsive and the continuous closed loops: the mishap draws,
    the estimator, the truth, the per-step records and the truth trace.

    Every truth sub-step (``los_check_step_s``) is kept for the LOS check, whatever
    ``record`` says; ``record = False`` only thins the returned trace to the nodes.
    """

    def __init__(self, sc: NrhoScenario, controller: str, seed: int | None,
                 n_draws: int) -> None:
        c = sc.controller
        self.sc, self.N, self.dt = sc, c.n_intervals, c.dt_s
        self.m = model(sc)
        rng = np.random.default_rng(sc.simulation.seed if seed is None else seed)
        self.theta, self.eps, self.add, self.bias = _mishap_draws(sc, rng, n_draws)
        self.controller = controller
        self.robust = controller == "robust"
        # the prior (dx_0, Sigma_0) with its weight S_0 (notes 7.3; zero by default [AMB])
        m0, cov0 = np.array(c.prior_mean, float), np.diag(np.square(c.prior_sigma))
        self.est = ExpWeightedDisturbanceEstimator(c.forgetting, 6, prior_mean=m0,
                                                   prior_cov=cov0,
                                                   covariance=c.covariance_form,
                                                   prior_weight=c.prior_weight)
        self.truth = NrhoTruth(NrhoTruthParameters(
            elliptic=sc.truth.elliptic, eccentricity=sc.truth.eccentricity,
            moon_true_anomaly_deg=sc.truth.moon_true_anomaly_deg,
            j_axis=sc.orbit.lvlh_j_axis))
        N = self.N
        # the estimate the k = 0 program is given: the prior (robust); none for the baseline
        self.mean, self.cov = (m0, cov0) if self.robust else (np.zeros(6), np.zeros((6, 6)))
        self.x_nodes = np.zeros((N + 1, 6))
        self.est_mean = np.zeros((N, 6))
        self.est_std = np.zeros((N, 6))
        self.ok = np.zeros(N, bool)
        self.status: list[str] = []
        self.attempts: list[tuple[str, ...]] = []
        self.solve_s = np.zeros(N)
        self.build_s = np.zeros(N)
        self.ts, self.xs, self.keep = [0.0], [sc.x0.copy()], [True]

    def estimate(self, k: int, dx: np.ndarray | None) -> tuple[Any, Any]:
        """Update the estimate with the measured disturbance ``dx`` (4.48) (robust, k >= 1)
        and record it; returns the ``(mean, cov)`` the controller is given (``None`` for the
        non-robust baseline)."""
        if dx is not None:
            self.mean, self.cov = self.est.update(dx)
        self.est_mean[k] = self.mean
        self.est_std[k] = np.sqrt(np.maximum(np.diag(self.cov), 0.0))
        return (self.mean, self.cov) if self.robust else (None, None)

    def solved(self, k: int, plan: Any) -> None:
        self.ok[k] = plan.ok
        self.status.append(plan.status)
        self.attempts.append(tuple(plan.attempts) or (plan.status,))
        self.solve_s[k], self.build_s[k] = plan.solve_s, plan.build_s

    def trace(self, t: float, x: np.ndarray, node: bool) -> None:
        self.ts.append(t)
        self.xs.append(x)
        self.keep.append(node)

    def finish(self, record: bool, dv_cmd: np.ndarray, dv_true: np.ndarray,
               drop_last: bool) -> NrhoRun:
        """The run: the LOS margins on every kept truth sample (``drop_last``: the last one
        is after the braking impulse), the metrics on all of them."""
        t = np.asarray(self.ts)
        x = np.asarray(self.xs)
        checked = x[:-1] if drop_last else x
        margin = np.min(self.sc.cone.margins(checked), axis=1)
        keep = np.ones(t.size, bool) if record else np.asarray(self.keep)
        run = NrhoRun(self.controller, t[keep], x[keep], np.arange(self.N + 1) * self.dt,
                      self.x_nodes, dv_cmd, dv_true, self.est_mean, self.est_std, self.ok,
                      self.status, self.solve_s, self.build_s, x[-1], margin,
                      qp_attempts=self.attempts)
        run.metrics = _metrics(self.sc, run, self.bias)
        if not record:  # the trace returned is thinned; the margins stay those checked
            run.los_margin = margin[keep[:margin.size]]
        return run


def simulate(sc: NrhoScenario, controller: str = "robust", seed: int | None = None,
             record: bool = True, *, progress: Callable[[int], None] | None = None
             ) -> NrhoRun:
    """One realization with the ``robust`` or ``nominal`` (non-robust) controller.

    Parameters
    ----------
    sc : NrhoScenario
        The scenario (preset ``impulsive`` or ``continuous`` plus overrides).
    controller : {"robust", "nominal"}
        The chance-constrained controller or the non-robust baseline (notes 6.4).
    seed : int, optional
        Seed of the mishap draws (default: ``simulation.seed``).
    record : bool
        Keep the whole truth trace in the run (default); ``False`` keeps the nodes only.
        The LOS cone is checked on every ``los_check_step_s`` sample either way.
    progress : callable, optional
        Told the index ``k`` of each control node as it starts (``0 .. n_intervals``).

    Returns
    -------
    NrhoRun
    """
    if controller not in ("robust", "nominal"):
        raise InputError("controller", controller, "must be robust or nominal")
    if sc.actuation == "continuous":
        return _simulate_continuous(sc, controller, seed, record, progress)
    c = sc.controller
    L = _Loop(sc, controller, seed, c.n_intervals + 1)
    m, N, dt, truth = L.m, L.N, L.dt, L.truth
    mpc = m.mpc
    linear = sc.simulation.linear_truth
    x0 = sc.x0
    y = None if linear else truth.initial_state(m.table.target_nd[0], x0)
    xl = x0.copy()
    nl = c.n_los
    # the linear model (no mismatch) advances on the STM grid dt / n_los
    n_sub = nl if linear else max(1, int(np.ceil(dt / sc.simulation.los_check_step_s)))
    dv_cmd = np.zeros((N + 1, 3))
    dv_true = np.zeros((N + 1, 3))
    prev_plan: np.ndarray | None = None
    prev_k = 0
    x_prev = None
    for k in range(N + 1):
        if progress is not None:
            progress(k)
        x_meas = xl if linear else truth.relative_lvlh(y)
        L.x_nodes[k] = x_meas
        if k == N:
            # braking impulse of the last plan at t_N (Algorithm 2 step 17)
            dv = prev_plan[N - prev_k] if prev_plan is not None else np.zeros(3)
        else:
            dx = (x_meas - mpc.predict_next_node(k - 1, x_prev, dv_cmd[k - 1])  # (4.48)
                  if L.robust and k >= 1 else None)
            mean, cov = L.estimate(k, dx)
            plan = mpc.plan(k, x_meas, mean, cov)
            L.solved(k, plan)
            if plan.ok:
                prev_plan, prev_k = plan.control, k
                dv = plan.control[0]
            elif c.infeasible_action == "previous-plan" and prev_plan is not None:
                dv = prev_plan[k - prev_k]
            else:
                dv = np.zeros(3)
        dv_cmd[k] = dv
        dvt = apply_mishap(dv, L.theta[k], L.eps[k], L.add[k])
        dv_true[k] = dvt
        x_prev = x_meas
        if linear:
            xl = xl.copy()
            xl[3:] += dvt
        else:
            y = truth.apply_impulse(y, dvt)
        if k == N:
            L.trace(N * dt, xl if linear else truth.relative_lvlh(y), True)
            break
        for i in range(n_sub):
            t_a = k * dt + i * dt / n_sub
            t_b = k * dt + (i + 1) * dt / n_sub
            if linear:
                xl = m.table.step_stm[k * nl + i] @ xl
                xnow = xl
            else:
                y = truth.propagate(t_a, y, t_b)
                xnow = truth.relative_lvlh(y)
            L.trace(t_b, xnow, i == n_sub - 1)
    return L.finish(record, dv_cmd, dv_true, drop_last=True)


def _simulate_continuous(sc: NrhoScenario, controller: str, seed: int | None,
                         record: bool, progress: Callable[[int], None] | None = None
                         ) -> NrhoRun:
    """The continuous-thrust loop: plan ``k`` drives ``[t_k, t_{k+1})`` (notes 11.5); the
    truth holds the acceleration constant over ``los_check_step_s`` sub-steps (its midpoint
    value) and draws the mishaps once per MPC interval (notes 9.4 [AMB])."""
    c = sc.controller
    if sc.simulation.linear_truth:
        raise InputError("simulation.linear_truth", True,
                         "the linear truth is only available for impulses")
    L = _Loop(sc, controller, seed, c.n_intervals)
    m, N, dt, truth = L.m, L.N, L.dt, L.truth
    mpc: ContinuousChanceMpc = m.mpc  # type: ignore[assignment]
    y = truth.initial_state(m.table.target_nd[0], sc.x0)
    n_sub = max(1, int(np.ceil(dt / sc.simulation.los_check_step_s)))
    us: list[np.ndarray] = []
    prev, prev_k = None, 0
    x_prev = None
    zeta_used = None
    off = 0.0
    tau_prev_end = dt
    effort = effort_applied = l1 = 0.0
    relax: list[float] = []  # LOS relaxation of each least-violation plan [m]
    for k in range(N):
        if progress is not None:
            progress(k)
        x_meas = truth.relative_lvlh(y)
        L.x_nodes[k] = x_meas
        dx = None
        if L.robust and k >= 1:
            # (4.48) with the plan in force on [t_{k-1}, t_k) at its local time
            z_prev = np.zeros((mpc.n_c, 3)) if zeta_used is None else zeta_used
            dx = x_meas - mpc.predict_next_node(k - 1, x_prev, z_prev, off)
        mean, cov = L.estimate(k, dx)
        # continuity with the plan applied on the previous interval, at its local time dt
        if zeta_used is None:
            u_state = np.zeros((3, 3))
        else:
            te = min(tau_prev_end, mpc.spline.tf)
            u_state = np.vstack([mpc.accel(zeta_used, te, nu)[0] for nu in range(3)])
        plan = mpc.plan(k, x_meas, mean, cov, u_state)
        L.solved(k, plan)
        if not plan.ok and c.infeasible_action == "least-violation":
            # the failed step is recorded as failed; the plan flown is the least-violation one
            lv, s_relax = mpc.plan_least_violation(k, x_meas, mean, cov, u_state)
            relax.append(s_relax if lv.ok else np.inf)
            if lv.ok:
                plan = lv
        if plan.ok:
            prev, prev_k = plan.control, k
        # the plan in force and its local time offset on this interval
        if plan.ok:
            zeta_used, off = plan.control, 0.0
        elif prev is not None and c.infeasible_action == "previous-plan":
            zeta_used, off = prev, (k - prev_k) * dt
        else:
            zeta_used, off = None, 0.0
        tau_prev_end = off + dt
        x_prev = x_meas
        for i in range(n_sub):
            t_a = k * dt + i * dt / n_sub
            t_b = k * dt + (i + 1) * dt / n_sub
            if zeta_used is None:
                u = np.zeros(3)
            else:
                tau = min(off + (i + 0.5) * dt / n_sub, mpc.spline.tf)
                u = mpc.accel(zeta_used, tau)[0]
            effort += float(u @ u) * (t_b - t_a)
            u_true = apply_mishap(u, L.theta[k], L.eps[k], L.add[k])
            effort_applied += float(u_true @ u_true) * (t_b - t_a)
            l1 += float(np.abs(u).sum()) * (t_b - t_a)
            y = truth.propagate(t_a, y, t_b, u_true)
            L.trace(t_b, truth.relative_lvlh(y), i == n_sub - 1)
            us.append(u)
    L.x_nodes[N] = truth.relative_lvlh(y)
    z = np.zeros((N + 1, 3))
    run = L.finish(record, z, z.copy(), drop_last=False)
    run.metrics["control_effort_m2_s4"] = effort / (N * dt)
    run.metrics["control_effort_um2_s4"] = effort / (N * dt) * 1e12
    # the same integral of the applied u* (mishaps included), and int |u|_1 dt (commanded)
    run.metrics["control_effort_applied_um2_s4"] = effort_applied / (N * dt) * 1e12
    run.metrics["control_l1_m_s"] = l1
    if c.infeasible_action == "least-violation":
        run.metrics["los_relaxation_steps"] = len(relax)
        run.metrics["los_relaxation_max_m"] = float(max(relax, default=0.0))
    # the continuous mishap bias is an acceleration
    run.metrics["additive_bias_l1_m_s2"] = run.metrics.pop("additive_bias_l1_m_s")
    u_all = np.asarray(us) if us else np.zeros((0, 3))
    run.u = u_all if record else u_all[n_sub - 1::n_sub]
    return run


def _counts(statuses: Iterable[str]) -> dict[str, int]:
    """``{status: count}``, sorted by status."""
    out: dict[str, int] = {}
    for st in statuses:
        out[st] = out.get(st, 0) + 1
    return dict(sorted(out.items()))


def _metrics(sc: NrhoScenario, run: NrhoRun, bias: np.ndarray) -> dict[str, Any]:
    viol = run.los_margin < -1e-9
    n_bad = int(np.sum(viol))
    rho_f = np.asarray(sc.controller.rho_f_m)
    vmag = np.linalg.norm(run.est_mean[:, 3:6], axis=1)
    return {
        "controller": run.controller,
        "los_satisfied": bool(n_bad == 0),
        "los_violations": n_bad,
        "los_min_margin_m": float(np.min(run.los_margin)),
        "dv_l1_m_s": float(np.sum(np.abs(run.dv_cmd))),
        "dv_l1_applied_m_s": float(np.sum(np.abs(run.dv_true))),
        "terminal_position_error_m": float(np.linalg.norm(run.x_final[:3] - rho_f)),
        "terminal_velocity_m_s": float(np.linalg.norm(run.x_final[3:6])),
        "qp_infeasible": int(np.sum(~run.qp_ok)),
        "qp_first_infeasible_step": (int(np.argmin(run.qp_ok)) if not run.qp_ok.all()
                                     else None),
        # the outcome of each step's program (the last one tried) and of every program tried
        # (solver status, e.g. DAQP flag 4 "optimal_inexact"; "rejected_*": failed row check)
        "qp_status_counts": _counts(a[-1] for a in run.qp_attempts),
        "qp_attempt_status_counts": _counts(s for a in run.qp_attempts for s in a),
        "qp_solve_median_s": float(np.median(run.qp_solve_s)),
        "qp_solve_max_s": float(np.max(run.qp_solve_s)),
        "qp_step_median_s": float(np.median(run.qp_solve_s + run.qp_build_s)),
        "disturbance_velocity_mean_m_s": float(np.mean(vmag[1:])) if vmag.size > 1 else 0.0,
        "disturbance_velocity_std_m_s": float(np.mean(np.linalg.norm(run.est_std[1:, 3:6],
                                                                      axis=1))),
        "additive_bias_l1_m_s": float(np.sum(np.abs(bias))),
    }
