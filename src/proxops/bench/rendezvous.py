"""Benchmark of the rendezvous MPC (thesis Tables 3.6 / 3.12; ``proxops bench rendezvous``).

Times, for one vehicle: the NLP (IPOPT, from the LP warm start; optional), then the 19 QPs of
one closed-loop realization (seed 1), each as matrix building (shift, linearization, Jacobians,
QP data) plus the solve on each of the project's backends (DAQP, Clarabel, OSQP); and, in the
same run, the same QPs through cvxpy (problem construction + canonicalization + Clarabel), the
baseline (OSQP, which needs its full iteration budget on these QPs, is timed on every sixth
QP only). Every QP is Jacobi-scaled as in the controller. Reported: median and max per QP
(wall time, and the CPU time of this process, ``*_cpu_*``, which a loaded machine inflates
less),
the controller's own step (``FlatnessMpc.step``: build + DAQP) replayed on the same QPs
(:data:`REPEATS` times, each QP's fastest repetition kept; median, p90, max and mean; per
step the DAQP calls of the idle-thruster reduction rounds, ``controller_daqp_calls``),
warm-started from the previous step's shifted duals (``controller_*``), cold
(``controller_cold_*``; the per-backend rows are cold solves too), without the idle-thruster
reduction (``controller_full_*``; every controller variant's per-step objective against
Clarabel's on the same QP, ``*_objective_gap_vs_clarabel``), freeing every variable that
fails the KKT test at once (``controller_free_all_*``: ``free_per_round = 0``, the fifth
session's rule), refactoring the least-distance form every round (``controller_refactor_*``:
``ldp_update = False``), with the wheel map compiled to C (``controller_jit_*``: ``jit_wheels =
True``, one compiled model shared by the repetitions), the ratios,
DAQP's setup / solve split (``daqp_setup_*``, ``daqp_solve_*``, cold; ``ldp_setup_*``,
``ldp_solve_*``: the controller's least-distance form, cold), the controller warm-started
with DAQP's own setup (``controller_daqp_setup_*``), the exact lifted
form of :meth:`~proxops.control.flatness.mpc.FlatnessMpc.build_lifted` on DAQP (``lifted_*``:
build, setup, solve, failures, objective against the dense form), the thesis's MATLAB +
Gurobi times
(QP 1.647 s mean cargo / 1.116 s lightweight, including matrix building; NLP 118.28 s /
68.93 s) and the objective agreement between our solve and cvxpy's.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

__all__ = ["REPEATS", "THESIS", "run"]

REPEATS = 7
"""Repetitions of the controller replays (the fastest of each QP's repetitions is kept)."""

THESIS = {"cargo": {"qp_mean_s": 1.6470, "qp_max_s": 1.8806, "nlp_s": 118.28},
          "lightweight": {"qp_mean_s": 1.1158, "qp_max_s": 2.0403, "nlp_s": 68.930},
          "software": "MATLAB, Gurobi (QP), IPOPT (NLP); hardware not reported"}


def _cvxpy_solve(H, f, C, lo, up, lb, ub) -> tuple[float, float, float]:
    import cvxpy as cp

    t, tc = time.perf_counter(), time.process_time()
    z = cp.Variable(H.shape[0])
    eq = lo == up
    fin = np.isfinite(lo) & ~eq
    cons = [z >= lb, z <= ub, C[~eq] @ z <= up[~eq]]
    if fin.any():
        cons.append(C[fin] @ z >= lo[fin])
    if eq.any():
        cons.append(C[eq] @ z == up[eq])
    prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(z, cp.psd_wrap(H)) + f @ z), cons)
    prob.solve(solver=cp.CLARABEL)
    return time.perf_counter() - t, time.process_time() - tc, float(prob.value)


def run(vehicle: str = "lightweight", plan_file: str | None = None, seed: int = 1,
        config: str | None = None, overrides: dict | None = None) -> dict[str, Any]:
    """Run the benchmark (module docstring); returns the JSON-ready result. ``plan_file``: a
    ``plan_nlp.npz`` of a ``proxops run rendezvous`` folder, used instead of solving (and
    timing) the NLP. ``config`` / ``overrides``: a scenario file and overrides on top of the
    vehicle's preset (default: the preset alone), e.g. to time an opt-in QP setting."""
    from proxops.control.flatness.mpc import FlatnessMpc, _one_blas_thread
    from proxops.control.qp_backends import make_backend
    from proxops.scenarios.rendezvous import load_scenario, plan_mission, run_closed_loop

    sc = load_scenario(config, preset=vehicle, overrides=overrides)
    out: dict[str, Any] = {"vehicle": vehicle, "thesis": THESIS.get(vehicle),
                           "load_average_1min": os.getloadavg()[0]}
    if config is not None or overrides:
        out["scenario"] = sc.name
        out["config"] = None if config is None else str(config)
        out["overrides"] = overrides or {}
    if plan_file is None:
        t = time.perf_counter()
        mp = plan_mission(sc)
        out["plan_wall_s"] = time.perf_counter() - t
        out["nlp_solve_s"] = mp.nlp.solve_s
        out["nlp_iterations"] = mp.nlp.iterations
        nlp_plan = mp.nlp.plan
    else:
        from proxops.control.flatness.warm_start import Plan

        z = np.load(plan_file)
        nlp_plan = Plan(z["dv"], z["c"])
        out["nlp_solve_s"] = None
        out["plan_file"] = str(plan_file)
    out["dv_nlp_m_s"] = nlp_plan.dv_total
    captured: list[tuple] = []

    class Capturing(FlatnessMpc):
        def step(self, k, x_k, attitude, reference):
            captured.append((k, x_k.copy(), tuple(a.copy() for a in attitude), reference))
            return super().step(k, x_k, attitude, reference)

    mpc = Capturing(sc.problem, sc.mpc)
    run_closed_loop(sc.problem, nlp_plan, mpc, sc.mishaps, seed)
    build, build_cpu, solves, cvx, cvx_cpu, agree, sizes = [], [], {}, [], [], [], []
    qp_ref: list[tuple] = []  # per captured QP: scaled (H, f), the scaling, Clarabel's optimum
    for i, (k, x_k, att, ref) in enumerate(captured):
        t, tc = time.perf_counter(), time.process_time()
        with _one_blas_thread():  # as in FlatnessMpc.step
            H, f, C, lo, up, lb, ub = mpc.build(k, x_k, att, ref)
        dsc = 1.0 / np.sqrt(np.diag(H))  # the controller's Jacobi scaling (FlatnessMpc.step)
        H = H * dsc[:, None] * dsc[None, :]
        C, f, lb, ub = C * dsc[None, :], f * dsc, lb / dsc, ub / dsc
        build.append(time.perf_counter() - t)
        build_cpu.append(time.process_time() - tc)
        sizes.append(C.shape[0])
        obj = None
        for name in ("daqp", "clarabel", "osqp"):
            if name == "osqp" and i % 6:  # OSQP needs ~20000 ADMM iterations here: sample it
                continue
            t, tc = time.perf_counter(), time.process_time()
            res = make_backend(name, H, C, lb, ub).solve(f, lo, up)
            solves.setdefault(name, []).append((time.perf_counter() - t + build[-1], res.ok,
                                                time.process_time() - tc + build_cpu[-1]))
            if name == sc.mpc.backend and res.ok:
                obj = float(f @ res.z + 0.5 * res.z @ H @ res.z)
            if name == "clarabel":  # the independent optimum the controller is judged by
                qp_ref.append((H, f, dsc, float(f @ res.z + 0.5 * res.z @ H @ res.z)
                               if res.ok else None))
        tw, tcpu, oc = _cvxpy_solve(H, f, C, lo, up, lb, ub)
        cvx.append(tw)
        cvx_cpu.append(tcpu)
        if obj is not None:
            agree.append(abs(obj - oc) / max(1.0, abs(oc)))
    # the controller's own step (FlatnessMpc.step: build, scaling, DAQP) replayed in order on
    # the captured QPs (windows cached, as for the per-backend rows), warm-started from the
    # previous step's shifted duals and cold
    from dataclasses import replace

    # each replay is repeated REPEATS times (a fresh controller each time: the same warm-start
    # sequence) and every QP keeps its fastest repetition, which removes most of the shared
    # machine's load noise; the first repetition's times are reported too (``*_first_*``)
    variants = (("controller", {}), ("controller_cold", {"warm_start": False}),
                ("controller_full", {"fix_idle_thrusters": False}),
                ("controller_free_all", {"free_per_round": 0}),
                ("controller_refactor", {"ldp_update": False}),
                ("controller_daqp_setup", {"daqp_form": "daqp"}),
                ("controller_jit", {"jit_wheels": True}))
    from proxops.control.flatness.model import PlanModel

    jit_model = PlanModel(sc.problem, jit=True)  # compiled once (~1 s), shared by the reps
    # the variants interleaved within each repetition (so that a load change on the shared
    # machine hits them alike), each QP's fastest repetition kept per variant
    cw = {tag: np.full((REPEATS, len(captured)), np.inf) for tag, _ in variants}
    cc = {tag: np.full((REPEATS, len(captured)), np.inf) for tag, _ in variants}
    ci: dict[str, list[int]] = {tag: [] for tag, _ in variants}
    gaps: dict[str, list[float]] = {tag: [] for tag, _ in variants}
    rounds: list[list] = []  # per step (first repetition): each DAQP call's size and work
    for rep in range(REPEATS):
        for tag, kw in variants:
            ctl = FlatnessMpc(sc.problem, replace(sc.mpc, **kw),
                              jit_model if kw.get("jit_wheels") else None)
            if rep == 0 and tag == "controller":
                inner = ctl._daqp

                def timed(H, *a, _inner=inner, _rounds=rounds, **k_):
                    tc0 = time.process_time()
                    r = _inner(H, *a, **k_)
                    _rounds[-1].append({"variables": int(H.shape[0]), "iterations": int(r[3]),
                                       "exit_flag": int(r[2]),
                                       "cpu_s": time.process_time() - tc0})
                    return r

                ctl._daqp = timed
            for j, (k, x_k, att, ref) in enumerate(captured):
                if rep == 0 and tag == "controller":
                    rounds.append([])
                t, tc = time.perf_counter(), time.process_time()
                st = ctl.step(k, x_k, att, ref)
                cw[tag][rep, j] = time.perf_counter() - t
                cc[tag][rep, j] = time.process_time() - tc
                if rep == 0:
                    ci[tag].append(st.iterations)
                    Hs, fs, dsc, oc = qp_ref[j]
                    if st.ok and oc is not None:  # objective of the step's plan vs Clarabel
                        zs = np.concatenate([(st.plan.dv - ref.dv).ravel("F"),
                                             (st.plan.c - ref.c).ravel("F")]) / dsc
                        gaps[tag].append((float(fs @ zs + 0.5 * zs @ Hs @ zs) - oc)
                                         / max(1.0, abs(oc)))
    if rounds:
        out["controller_daqp_calls"] = rounds
    for tag, _ in variants:
        if captured:
            w, c = cw[tag].min(axis=0), cc[tag].min(axis=0)
            out[f"{tag}_step_median_s"] = float(np.median(w))
            out[f"{tag}_step_max_s"] = float(np.max(w))
            out[f"{tag}_step_cpu_median_s"] = float(np.median(c))
            out[f"{tag}_step_cpu_p90_s"] = float(np.percentile(c, 90))
            out[f"{tag}_step_cpu_max_s"] = float(np.max(c))
            out[f"{tag}_step_cpu_mean_s"] = float(np.mean(c))
            out[f"{tag}_step_p90_s"] = float(np.percentile(w, 90))
            out[f"{tag}_first_step_cpu_median_s"] = float(np.median(cc[tag][0]))
            out[f"{tag}_first_step_cpu_max_s"] = float(np.max(cc[tag][0]))
            out[f"{tag}_iterations_median"] = float(np.median(ci[tag]))
            if gaps[tag]:  # (objective - Clarabel's) / max(1, |Clarabel's|), per step
                out[f"{tag}_objective_gap_vs_clarabel"] = gaps[tag]
                out[f"{tag}_objective_gap_vs_clarabel_max"] = float(max(gaps[tag]))
    # DAQP's own split on the controller's (scaled) QPs, cold: setup (Cholesky of H and
    # M = C R^-1, in DAQP's C loops) and the active-set solve; and the exact lifted form
    # (FlatnessMpc.build_lifted: diagonal Hessian, no factorization) on the same QPs, its
    # failures counted and its optimum compared with the dense form's objective
    import daqp
    from scipy import linalg

    split: dict[str, list[float]] = {n: [] for n in ("setup", "solve", "lbuild", "lsetup",
                                                     "lsolve", "lerr")}
    lifted_fail = 0
    for k, x_k, att, ref in captured:
        H, f, C, lo, up, lb, ub = mpc.build(k, x_k, att, ref)
        dsc = 1.0 / np.sqrt(np.diag(H))
        Hs, Cs = H * dsc[:, None] * dsc[None, :], C * dsc[None, :]
        bu = np.minimum(np.concatenate([ub / dsc, up]), 1e30)
        bl = np.maximum(np.concatenate([lb / dsc, lo]), -1e30)
        tc = time.process_time()
        m = daqp.Model()
        m.settings = {"primal_tol": 1e-8, "iter_limit": 1000}
        m.setup(Hs, f * dsc, Cs, bu, bl, np.zeros(bu.size, np.int32))
        t1 = time.process_time()
        z, _, flag, _ = m.solve()
        split["setup"].append(t1 - tc)
        split["solve"].append(time.process_time() - t1)
        # the controller's least-distance form (FlatnessMpc._solve_daqp, daqp_form = "ldp"),
        # cold, one BLAS thread as in the controller
        with _one_blas_thread():
            tc = time.process_time()
            R = linalg.cholesky(Hs, lower=False, check_finite=False)
            Ri = linalg.solve_triangular(R, np.eye(R.shape[0]), lower=False,
                                         check_finite=False)
            m = daqp.Model()
            m.settings = {"primal_tol": 1e-8, "iter_limit": 1000}
            m.setup(np.eye(R.shape[0]), Ri.T @ (f * dsc), np.vstack([Ri, Cs @ Ri]), bu, bl,
                    np.zeros(bu.size, np.int32))
            t1 = time.process_time()
            m.solve()
            split.setdefault("ldp_setup", []).append(t1 - tc)
            split.setdefault("ldp_solve", []).append(time.process_time() - t1)
        tc = time.process_time()
        h, fl, Cl, lol, upl, lbl, ubl, _ = mpc.build_lifted(k, x_k, att, ref)
        t1 = time.process_time()
        bu = np.minimum(np.concatenate([ubl, upl]), 1e30)
        bl = np.maximum(np.concatenate([lbl, lol]), -1e30)
        m = daqp.Model()
        m.settings = {"primal_tol": 1e-8, "iter_limit": 1000}
        m.setup(np.diag(h), fl, Cl, bu, bl, np.zeros(bu.size, np.int32))
        t2 = time.process_time()
        zl, _, flag_l, _ = m.solve()
        split["lbuild"].append(t1 - tc)
        split["lsetup"].append(t2 - t1)
        split["lsolve"].append(time.process_time() - t2)
        if flag_l <= 0 or flag <= 0:
            lifted_fail += flag_l <= 0
            continue
        zd = np.asarray(z) * dsc
        zz = np.asarray(zl)[:H.shape[0]]
        od, ol = (float(f @ v + 0.5 * v @ H @ v) for v in (zd, zz))
        split["lerr"].append(abs(ol - od) / max(1.0, abs(od)))
    if captured:
        out["daqp_setup_cpu_median_s"] = float(np.median(split["setup"]))
        out["daqp_solve_cpu_median_s"] = float(np.median(split["solve"]))
        out["ldp_setup_cpu_median_s"] = float(np.median(split["ldp_setup"]))
        out["ldp_solve_cpu_median_s"] = float(np.median(split["ldp_solve"]))
        out["lifted_build_cpu_median_s"] = float(np.median(split["lbuild"]))
        out["lifted_daqp_setup_cpu_median_s"] = float(np.median(split["lsetup"]))
        out["lifted_daqp_solve_cpu_median_s"] = float(np.median(split["lsolve"]))
        out["lifted_daqp_failures"] = int(lifted_fail)
        out["lifted_objective_rel_diff_max"] = (float(max(split["lerr"])) if split["lerr"]
                                                else None)
    b = np.asarray(build)
    out["qp_count"] = len(captured)
    out["qp_rows_median"] = int(np.median(sizes))
    out["qp_variables"] = int(captured[0][3].dv.size + captured[0][3].c.size) if captured else 0
    out["build_median_s"] = float(np.median(b))
    out["build_max_s"] = float(b.max())
    out["build_cpu_median_s"] = float(np.median(build_cpu))
    for name, v in solves.items():
        tt = np.array([x[0] for x in v])  # build + solve
        out[f"{name}_step_median_s"] = float(np.median(tt))
        out[f"{name}_step_max_s"] = float(tt.max())
        tcpu = np.array([x[2] for x in v])  # CPU time of this process: less load-dependent
        out[f"{name}_step_cpu_median_s"] = float(np.median(tcpu))
        out[f"{name}_step_cpu_max_s"] = float(tcpu.max())
        out[f"{name}_failures"] = int(sum(not x[1] for x in v))
        out[f"{name}_timed"] = len(v)
    c = np.asarray(cvx) + b
    out["cvxpy_step_median_s"] = float(np.median(c))
    out["cvxpy_step_max_s"] = float(c.max())
    out["cvxpy_step_cpu_median_s"] = float(np.median(np.asarray(cvx_cpu) + np.asarray(
        build_cpu)))
    main = sc.mpc.backend
    out["backend"] = main
    out["speedup_vs_cvxpy"] = out["cvxpy_step_median_s"] / out[f"{main}_step_median_s"]
    th = THESIS.get(vehicle, {})
    if th:
        out["speedup_vs_thesis_qp_mean"] = th["qp_mean_s"] / out[f"{main}_step_median_s"]
        out["speedup_vs_thesis_qp_mean_cpu"] = th["qp_mean_s"] / out[
            f"{main}_step_cpu_median_s"]
    out["objective_rel_diff_vs_cvxpy_max"] = float(max(agree)) if agree else None
    return out
