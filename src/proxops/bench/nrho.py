"""Benchmark of the NRHO chance-constrained MPC (``proxops bench nrho --json``).

Measured in one run: the STM precomputation (the LVLH STM table over ``2 N`` intervals,
thesis Algorithm 2 step 2) and the per-step QP data (Algorithm 2 step 3, built once per step
index); then the closed-loop states of one robust realization are replayed and every step's
program (4.47) is timed as matrix/vector building plus solve on DAQP (the default), OSQP and
Clarabel with the same condensed data (wall time, and the thread's CPU time beside it, which
does not count the time the process waited for a core on a loaded machine), and through
cvxpy (the problem built from the same arrays at every step and solved by Clarabel: the
baseline). Each backend's solution is compared
with DAQP's.

The continuous-thrust variant is timed the same way: its precomputation is the STM table on
the Simpson sub-grid plus the (4.37) integrals of every step (thesis Table 4.5 "incl.
continuous-control integrals"), then the per-step B-spline program of one replayed robust
realization on DAQP, OSQP and Clarabel, and through cvxpy + Clarabel.

Thesis (MATLAB + Gurobi): impulsive (Table 4.4) STM 1.3659 s, R-MPC 0.2631 s mean; continuous
(Table 4.5) STM 3.2649 s, R-MPC 1.1726 s mean. Target: the QP step at least 100x faster
(<= 2.6 ms impulsive, <= 12 ms continuous).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

__all__ = ["THESIS", "in_loop_steps", "run", "run_continuous"]

THESIS = {"impulsive_stm_mean_s": 1.3659, "impulsive_rmpc_mean_s": 0.2631,
          "impulsive_nrmpc_mean_s": 0.2467, "continuous_stm_mean_s": 3.2649,
          "continuous_rmpc_mean_s": 1.1726, "software": "MATLAB ode45 + Gurobi"}


def _stats(v) -> dict[str, float]:
    a = np.asarray(v, float)
    return {"median_s": float(np.median(a)), "mean_s": float(a.mean()),
            "p90_s": float(np.percentile(a, 90)), "max_s": float(a.max()), "n": int(a.size)}


def _replay(mpc: Any, steps: list[tuple]) -> tuple[dict[str, Any], list]:
    """Time ``mpc.plan`` on the recorded ``steps`` (after two warm-up calls for the solver
    workspaces): wall / thread-CPU / solve-only statistics, the number solved, and each
    plan's ``control`` (impulses or control points) for the cross-solver comparison."""
    for st in steps[:2]:
        mpc.plan(*st)
    total, cpu, solve, ok, sol = [], [], [], 0, []
    for st in steps:
        w0, c0 = time.perf_counter(), time.thread_time()
        p = mpc.plan(*st)
        total.append(time.perf_counter() - w0)
        cpu.append(time.thread_time() - c0)
        solve.append(p.solve_s)
        ok += p.ok
        sol.append(p.control)
    return {**_stats(total), "cpu": _stats(cpu), "solve_only": _stats(solve), "solved": ok}, sol


def _cvxpy_step(d: dict[str, np.ndarray]) -> np.ndarray | None:
    """The program ``min 1/2 z'Hz + f'z, lower <= C z <= upper`` (and ``lb <= z <= ub`` if
    ``d`` has them: the impulsive box) built and solved by cvxpy + Clarabel; ``None`` if the
    solver fails."""
    import cvxpy as cp

    z = cp.Variable(d["H"].shape[0])
    lo, hi = d["lower"], d["upper"]
    eq = lo == hi
    up = np.isfinite(hi) & ~eq
    dn = np.isfinite(lo) & ~eq
    cons = [d["C"][up] @ z <= hi[up]]
    if "lb" in d:
        cons += [z >= d["lb"], z <= d["ub"]]
    if dn.any():
        cons.append(d["C"][dn] @ z >= lo[dn])
    if eq.any():
        cons.append(d["C"][eq] @ z == hi[eq])
    prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(z, cp.psd_wrap(d["H"])) + d["f"] @ z),
                      cons)
    try:
        prob.solve(solver="CLARABEL")
    except cp.error.SolverError:  # counted as a baseline failure by the caller
        return None
    return z.value


def in_loop_steps(preset: str, seeds: tuple[int, ...] = (1, 1000, 1001),
                  overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Per-step CPU time of the default (DAQP) program inside the closed loop.

    The thread CPU time of every ``plan`` call of :func:`~proxops.scenarios.nrho.simulate`
    for both controllers over ``seeds`` in one process (each step index's workspace cold in
    the first run, warm after, as in a campaign). Unlike the replay of :func:`run`, the
    programs are those the loop actually solves.

    Parameters
    ----------
    preset : {"impulsive", "continuous"}
        The scenario preset.
    seeds : tuple of int
        The realizations.
    overrides : dict, optional
        Scenario overrides (e.g. ``{"controller": {"warm_start": "workspace"}}``).

    Returns
    -------
    dict with ``robust`` / ``nominal`` statistics (:func:`_stats` of the CPU seconds, plus
    ``iterations_mean``, the solver's mean iterations per plan) and ``dv_l1_m_s`` / ``effort``
    per seed (the metric of the runs, to compare settings that must not change the plans).
    """
    from proxops.scenarios.nrho import load_scenario, model, simulate

    sc = load_scenario(None, preset, overrides)
    mpc = model(sc).mpc
    orig = mpc.plan  # the bound method; the wrapper shadows it on the instance
    cpu: list[float] = []
    its: list[int] = []

    def timed(*a, **kw):
        c0 = time.thread_time()
        p = orig(*a, **kw)
        cpu.append(time.thread_time() - c0)
        its.append(p.iterations)
        return p

    out: dict[str, Any] = {"seeds": list(seeds)}
    key = "dv_l1_m_s" if preset == "impulsive" else "control_effort_um2_s4"
    mpc.plan = timed
    try:
        for ctl in ("robust", "nominal"):
            cpu.clear()
            its.clear()
            metric = [simulate(sc, ctl, s, record=False).metrics[key] for s in seeds]
            out[ctl] = {**_stats(cpu), "iterations_mean": float(np.mean(its)), key: metric}
    finally:
        del mpc.plan  # back to the class's method
    return out


def run_continuous(seed: int = 1) -> dict[str, Any]:
    """The continuous-thrust rows of the benchmark (see the module docstring)."""
    from dataclasses import replace

    from proxops.astro.crtbp import nrho, relative_stm_table
    from proxops.control.chance.continuous import ContinuousChanceMpc
    from proxops.estimation.disturbance import ExpWeightedDisturbanceEstimator
    from proxops.scenarios.nrho.config import load_scenario
    from proxops.scenarios.nrho.mission import simulate

    sc = load_scenario(None, "continuous")
    c = sc.controller
    orbit = nrho(sc.orbit.resonance)
    stm, mpc0 = [], None
    for _ in range(2):
        w0 = time.perf_counter()
        tab = relative_stm_table(orbit, 0.5 * orbit.period, c.dt_s / (c.n_los * c.n_quad),
                                 2 * c.n_intervals * c.n_los * c.n_quad,
                                 j_axis=sc.orbit.lvlh_j_axis)
        mpc0 = ContinuousChanceMpc(tab, sc.controller.continuous_settings(), sc.cone)
        for k in range(c.n_intervals):
            mpc0.step_data(k)
        stm.append(time.perf_counter() - w0)
    mpcs, prep = {}, {}
    for name in ("daqp", "osqp", "clarabel"):
        m = ContinuousChanceMpc(tab, replace(sc.controller.continuous_settings(), backend=name),
                                sc.cone)
        m._steps = {k: replace(d, backends={}) for k, d in mpc0._steps.items()}
        w0 = time.perf_counter()
        m.prepare()
        prep[name] = time.perf_counter() - w0
        mpcs[name] = m
    ref = mpcs["daqp"]
    run1 = simulate(sc, "robust", seed)
    # replay: the states of the run, its estimates and the continuity rows of DAQP's plans
    est = ExpWeightedDisturbanceEstimator(c.forgetting, 6, covariance=c.covariance_form)
    mean, cov = np.zeros(6), np.zeros((6, 6))
    steps, zeta = [], None
    for k in range(c.n_intervals):
        if k >= 1:
            mean, cov = est.update(run1.x_nodes[k] - ref.predict_next_node(k - 1,
                                                                            run1.x_nodes[k - 1],
                                                                            zeta))
        u_state = (np.zeros((3, 3)) if zeta is None else
                   np.vstack([ref.accel(zeta, c.dt_s, nu)[0] for nu in range(3)]))
        steps.append((k, run1.x_nodes[k].copy(), mean.copy(), cov.copy(), u_state))
        p = ref.plan(k, run1.x_nodes[k], mean, cov, u_state)
        zeta = p.control if p.ok else zeta
    be1 = ref._backend(1, "soft")[0]
    red = getattr(be1, "reduction", None)
    out: dict[str, Any] = {"continuous_stm_precompute": _stats(stm),
                           "continuous_qp_prepare_s": prep,
                           "continuous_qp_size": {
                               "variables": 3 * ref.n_c,
                               "rows": int(ref._backend(1, "soft")[1].shape[0]),
                               # after eliminate_fixed: the program DAQP solves
                               "variables_solved": (3 * ref.n_c if red is None
                                                    else int(red["free"].size)),
                               "rows_solved": int(be1._C.shape[0]) if hasattr(be1, "_C")
                               else None}}
    sols: dict[str, list] = {}
    for name, mpc in mpcs.items():
        out[f"continuous_qp_step_{name}"], sols[name] = _replay(mpc, steps)
    for name in ("osqp", "clarabel"):
        diffs = [float(np.max(np.abs(a - b))) for a, b in zip(sols[name], sols["daqp"],
                                                              strict=True)
                 if a is not None and b is not None]
        out[f"continuous_qp_step_{name}"]["max_zeta_diff_vs_daqp_m_s2"] = max(diffs,
                                                                               default=None)
    total, cpu, dev, failed = [], [], [], 0
    for st in steps[1:]:
        w0, c0 = time.perf_counter(), time.thread_time()
        z = _cvxpy_step(ref.qp_data(*st))
        total.append(time.perf_counter() - w0)
        cpu.append(time.thread_time() - c0)
        failed += z is None
        zd = sols["daqp"][st[0]]
        if z is not None and zd is not None:
            dev.append(float(np.max(np.abs(z * 1e-6 - zd.ravel()))))
    out["continuous_qp_step_cvxpy_clarabel"] = {**_stats(total), "cpu": _stats(cpu),
                                                "solver_failures": failed,
                                                "max_zeta_diff_vs_daqp_m_s2": max(dev,
                                                                                  default=None)}
    out["continuous_ratios"] = {
        "cvxpy_over_daqp_median": out["continuous_qp_step_cvxpy_clarabel"]["median_s"]
        / out["continuous_qp_step_daqp"]["median_s"],
        "thesis_rmpc_mean_over_daqp_mean": THESIS["continuous_rmpc_mean_s"]
        / out["continuous_qp_step_daqp"]["mean_s"],
        "thesis_stm_over_stm_mean": THESIS["continuous_stm_mean_s"]
        / out["continuous_stm_precompute"]["mean_s"],
    }
    out["continuous_target_qp_step_s"] = 12e-3
    return out


def _n_solved(mpc: Any, n: int) -> int:
    """Variables of the impulsive soft program DAQP solves (``eliminate_fixed``)."""
    keep = getattr(mpc._backend(1, "soft")[0], "keep", None)
    return n if keep is None else int(keep.size)


def run(seed: int = 1) -> dict[str, Any]:
    """Time the precomputation and the per-step QP; returns the JSON-ready result."""
    import os

    from proxops.astro.crtbp import nrho, relative_stm_table
    from proxops.control.chance import ImpulsiveChanceMpc
    from proxops.estimation.disturbance import ExpWeightedDisturbanceEstimator
    from proxops.scenarios.nrho.config import load_scenario
    from proxops.scenarios.nrho.mission import simulate

    sc = load_scenario()
    c = sc.controller
    orbit = nrho(sc.orbit.resonance)
    nrep = 3
    stm = []
    for _ in range(nrep):
        w0 = time.perf_counter()
        tab = relative_stm_table(orbit, 0.5 * orbit.period, c.dt_s / c.n_los,
                                 2 * c.n_intervals * c.n_los, j_axis=sc.orbit.lvlh_j_axis)
        stm.append(time.perf_counter() - w0)
    mpcs = {}
    prep = {}
    for name in ("daqp", "osqp", "clarabel"):
        from dataclasses import replace

        mpcs[name] = ImpulsiveChanceMpc(
            tab, replace(sc.controller.impulsive_settings(), backend=name), sc.cone)
        w0 = time.perf_counter()
        mpcs[name].prepare()
        prep[name] = time.perf_counter() - w0
    # one robust realization gives the states and estimates to replay
    run1 = simulate(sc, "robust", seed)
    est = ExpWeightedDisturbanceEstimator(c.forgetting, 6, covariance=c.covariance_form)
    steps = []
    mean, cov = np.zeros(6), np.zeros((6, 6))
    ref = mpcs["daqp"]
    for k in range(c.n_intervals):
        if k >= 1:
            dx = run1.x_nodes[k] - ref.predict_next_node(k - 1, run1.x_nodes[k - 1],
                                                         run1.dv_cmd[k - 1])
            mean, cov = est.update(dx)
        steps.append((k, run1.x_nodes[k].copy(), mean.copy(), cov.copy()))
    out: dict[str, Any] = {"thesis": THESIS, "cpu_count": os.cpu_count(),
                           "load_avg_1min": os.getloadavg()[0],
                           "stm_precompute": _stats(stm), "qp_prepare_s": prep,
                           "qp_size": {"variables": 3 * (c.n_intervals + 1),
                                       "los_rows": 5 * c.n_los * c.n_intervals,
                                       "variables_solved": _n_solved(ref, 3 * (c.n_intervals
                                                                               + 1))}}
    sols: dict[str, list] = {}
    for name, mpc in mpcs.items():
        out[f"impulsive_qp_step_{name}"], sols[name] = _replay(mpc, steps)
    # cvxpy baseline on the same arrays (soft program, k >= 1)
    total, cpu, dev, failed = [], [], [], 0
    for k, x, m, s in steps[1:]:
        w0, c0 = time.perf_counter(), time.thread_time()
        z = _cvxpy_step(ref.qp_data(k, x, m, s))
        total.append(time.perf_counter() - w0)
        cpu.append(time.thread_time() - c0)
        failed += z is None
        if z is not None and sols["daqp"][k] is not None:
            dev.append(float(np.max(np.abs(z * 1e-3 - sols["daqp"][k].ravel()))))
    out["impulsive_qp_step_cvxpy_clarabel"] = {**_stats(total), "cpu": _stats(cpu),
                                               "solver_failures": failed,
                                               "max_dv_diff_vs_daqp_m_s": max(dev, default=None)}
    for name in ("osqp", "clarabel"):
        diffs = [float(np.max(np.abs(a - b))) for a, b in zip(sols[name], sols["daqp"],
                                                              strict=True)
                 if a is not None and b is not None]
        out[f"impulsive_qp_step_{name}"]["max_dv_diff_vs_daqp_m_s"] = max(diffs, default=None)
    base = out["impulsive_qp_step_cvxpy_clarabel"]["median_s"]
    best = out["impulsive_qp_step_daqp"]["median_s"]
    out["ratios"] = {
        "cvxpy_over_daqp_median": base / best,
        "thesis_rmpc_mean_over_daqp_mean": THESIS["impulsive_rmpc_mean_s"]
        / out["impulsive_qp_step_daqp"]["mean_s"],
        "thesis_stm_over_stm_mean": THESIS["impulsive_stm_mean_s"]
        / out["stm_precompute"]["mean_s"],
    }
    out["target_qp_step_s"] = 2.6e-3
    out.update(run_continuous(seed))
    # the replay above re-plans recorded states; the closed loop's own programs can be harder
    out["in_loop_cpu"] = {p: in_loop_steps(p) for p in ("impulsive", "continuous")}
    return out
