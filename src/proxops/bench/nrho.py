"""Benchmark of the NRHO chance-constrained MPC (``proxops bench nrho --json``).

Measured in one run: the STM precomputation (the LVLH STM table over ``2 N`` intervals,
thesis Algorithm 2 step 2) and the per-step QP data (Algorithm 2 step 3, built once per step
index); then the closed-loop states of one robust realization are replayed and every step's
program (4.47) is timed as matrix/vector building plus solve on DAQP (the default), OSQP and
Clarabel with the same condensed data, and through cvxpy (the problem built from the same
arrays at every step and solved by Clarabel: the baseline). Each backend's solution is compared
with DAQP's.

Thesis (MATLAB + Gurobi, Table 4.4, impulsive): STM 1.3659 s mean, R-MPC 0.2631 s mean.
Target: the QP step at least 100x faster (<= 2.6 ms). The continuous-thrust variant is not
implemented in this version, so its row is absent.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

__all__ = ["THESIS", "run"]

THESIS = {"impulsive_stm_mean_s": 1.3659, "impulsive_rmpc_mean_s": 0.2631,
          "impulsive_nrmpc_mean_s": 0.2467, "continuous_stm_mean_s": 3.2649,
          "continuous_rmpc_mean_s": 1.1726, "software": "MATLAB ode45 + Gurobi"}


def _stats(v) -> dict[str, float]:
    a = np.asarray(v, float)
    return {"median_s": float(np.median(a)), "mean_s": float(a.mean()),
            "p90_s": float(np.percentile(a, 90)), "max_s": float(a.max()), "n": int(a.size)}


def run(seed: int = 1) -> dict[str, Any]:
    """Time the precomputation and the per-step QP; returns the JSON-ready result."""
    import os

    import cvxpy as cp

    from proxops.astro.crtbp import nrho, relative_stm_table
    from proxops.control.chance import ImpulsiveChanceMpc
    from proxops.estimation.disturbance import ExpWeightedDisturbanceEstimator
    from proxops.scenarios.nrho.config import load_scenario
    from proxops.scenarios.nrho.mission import _settings, simulate

    sc = load_scenario()
    c = sc.controller
    orbit = nrho(sc.orbit.resonance)
    nrep = 3
    stm = []
    for _ in range(nrep):
        w0 = time.perf_counter()
        tab = relative_stm_table(orbit, 0.5 * orbit.period, c.dt_s / c.n_los,
                                 2 * c.n_intervals * c.n_los)
        stm.append(time.perf_counter() - w0)
    mpcs = {}
    prep = {}
    for name in ("daqp", "osqp", "clarabel"):
        from dataclasses import replace

        mpcs[name] = ImpulsiveChanceMpc(tab, replace(_settings(sc), backend=name), sc.cone)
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
                                       "los_rows": 5 * c.n_los * c.n_intervals}}
    sols: dict[str, list] = {}
    for name, mpc in mpcs.items():
        for k, x, m, s in steps[:2]:  # warm the workspaces
            mpc.plan(k, x, m, s)
        total, solve, ok = [], [], 0
        sols[name] = []
        for k, x, m, s in steps:
            w0 = time.perf_counter()
            p = mpc.plan(k, x, m, s)
            total.append(time.perf_counter() - w0)
            solve.append(p.solve_s)
            ok += p.ok
            sols[name].append(p.dv)
        out[f"impulsive_qp_step_{name}"] = {**_stats(total), "solve_only": _stats(solve),
                                            "solved": ok}
    # cvxpy baseline on the same arrays (soft program, k >= 1)
    total, dev = [], []
    for k, x, m, s in steps[1:]:
        w0 = time.perf_counter()
        d = ref.qp_data(k, x, m, s)
        z = cp.Variable(d["H"].shape[0])
        prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(z, cp.psd_wrap(d["H"])) + d["f"] @ z),
                          [z >= d["lb"], z <= d["ub"], d["C"] @ z <= d["upper"]])
        prob.solve(solver="CLARABEL")
        total.append(time.perf_counter() - w0)
        if z.value is not None and sols["daqp"][k] is not None:
            dev.append(float(np.max(np.abs(z.value * 1e-3 - sols["daqp"][k].ravel()))))
    out["impulsive_qp_step_cvxpy_clarabel"] = {**_stats(total),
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
    out["continuous"] = "not implemented in this version"
    return out
