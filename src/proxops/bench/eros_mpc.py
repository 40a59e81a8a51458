"""Benchmark of the Eros orbit and attitude MPC steps (``proxops bench eros-mpc --json``).

One MPC step = guidance on the nodes + linearization (central differences of the compiled
model) + Φ / Γ / drift integration + condensing + the box QP. Timed over a sequence of
steps along the i0 = 90 deg reference (orbit: 4x4 estimated gravity, N = 40, 360 s,
out-of-plane increment nullified; attitude: 2x2 gravity-gradient model, N = 10, 36 s), with
the tracking state displaced so that the box constraints are active on some steps. In the
same run, the same condensed QP (H, f, bounds) is solved through cvxpy (Clarabel) as the
baseline, and the other QP backend (OSQP or DAQP) too; their solutions are compared.

Wall and CPU (``time.process_time``) times are both reported: on a shared, loaded machine the
wall time includes waiting for a core, the CPU time does not. BLAS runs on one thread, as in
the closed loop (:func:`proxops.scenarios.eros.scheduler.one_blas_thread`).

The closed loop's attitude steps share one discretization per orbit-MPC period
(``GncLoop.reuse_attitude_model``): ``attitude_lag_period_*`` times that path, one
:meth:`AttitudeMpc.prepare` over the 19 intervals plus ten :meth:`AttitudeMpc.step_in`, and
``attitude_lag_step_in_loop_cpu_*`` is its CPU per attitude step (the period's total / 10).

Thesis Table 6.13 (hardware and language unstated): orbit MPC 3.721 s mean (max 4.097 s),
attitude MPC 1.645 s mean (max 2.408 s). Targets: <= 37 ms orbit, <= 16 ms attitude.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np

__all__ = ["THESIS", "run"]

THESIS = {"orbit_mpc_mean_s": 3.721, "orbit_mpc_max_s": 4.097, "attitude_mpc_mean_s": 1.645,
          "attitude_mpc_max_s": 2.408, "target_orbit_s": 0.037, "target_attitude_s": 0.016}


def _stats(prefix: str, v) -> dict[str, float]:
    a = np.asarray(v, float)
    return {f"{prefix}_median_s": float(np.median(a)), f"{prefix}_max_s": float(a.max()),
            f"{prefix}_mean_s": float(a.mean()), f"{prefix}_n": int(a.size)}


def _on_circle(x: np.ndarray, mu: float, a_ref: float, t: float) -> np.ndarray:
    """The MEE ``x`` with its true longitude L moved along the circular reference to ``t``."""
    xk = x.copy()
    xk[5] = np.sqrt(mu / a_ref**3) * t
    return xk


def _cvxpy_qp(H, f, lb, ub):
    import cvxpy as cp

    z = cp.Variable(f.size)
    Hs = 0.5 * (H + H.T)
    prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(z, cp.psd_wrap(Hs)) + f @ z),
                      [z >= lb, z <= ub])
    t0 = time.perf_counter()
    prob.solve(solver="CLARABEL")
    return z.value, time.perf_counter() - t0


def _qp_data(mpc, x0, ref):
    """The condensed QP (H, f, lb, ub) that :meth:`LtvMpc.step` solves (same code path)."""
    captured = {}
    real = mpc._qp

    class Spy:
        name = real.name

        def solve(self, H, f, lb, ub):
            captured.update(H=H.copy(), f=f.copy(), lb=lb.copy(), ub=ub.copy())
            return real.solve(H, f, lb, ub)
    mpc._qp = Spy()
    try:
        st = mpc.step(x0, ref)
    finally:
        mpc._qp = real
    return st, captured


def run(steps: int = 30, inclination_deg: float = 90.0, seed: int = 0) -> dict[str, Any]:
    """Time ``steps`` orbit and attitude MPC steps; returns the JSON-ready result."""
    from proxops.scenarios.eros.scheduler import one_blas_thread

    with one_blas_thread():
        return _run(steps, inclination_deg, seed)


def _run(steps: int, inclination_deg: float, seed: int) -> dict[str, Any]:
    from proxops.astro.gravity_sh import load_near15a
    from proxops.scenarios.eros.control import AttitudeMpc, MpcTuning, OrbitMpc
    from proxops.scenarios.eros.gnc_models import Asteroid
    from proxops.scenarios.eros.guidance import AttitudeGuidance, OrbitGuidance

    rng = np.random.default_rng(seed)
    field = load_near15a()
    ast = Asteroid(field.mu, field.radius, 2.0 * np.pi / (5.27 * 3600.0))
    F4, F2 = field.truncated(4), field.truncated(2)
    a_ref = 34e3
    out: dict[str, Any] = {"thesis": THESIS, "steps": steps, "cpu_count": os.cpu_count(),
                           "load_average": list(os.getloadavg())}
    x = np.array([a_ref, 0.0, 0.0, np.tan(np.radians(inclination_deg) / 2), 0.0, 0.0])
    for solver, other in (("daqp", "osqp"), ("osqp", "daqp")):
        tun = MpcTuning(solver=solver)
        og = OrbitGuidance(ast, a_ref, F4.C, F4.S, 4)
        om = OrbitMpc(ast, a_ref, tun, F4.C, F4.S, 4)
        ag = AttitudeGuidance(ast, og)
        am = AttitudeMpc(ast, tun, F2.C, F2.S, 2)
        # warm-up (numba compilation and solver setup) outside the timing
        ref = og.reference(om.mpc.nodes(0.0), x)
        om.mpc.step(x, ref)
        ag.set_orbit_reference(ref)
        aref, nodes = ag.reference(am.mpc.nodes(0.0))
        am.set_nodes(nodes)
        am.mpc.step(aref.x[0], aref)
        t_orb, t_att, parts_o, parts_a = [], [], [], []
        c_orb, c_att = [], []  # CPU time (process_time): not inflated by a loaded machine
        qp_cvx_o, qp_cvx_a, dev_o, dev_a, fails = [], [], [], [], 0
        for k in range(steps):
            tk = 360.0 * k
            xk = _on_circle(x, ast.mu, a_ref, tk)
            xk[:3] += [rng.normal(0, 300.0), rng.normal(0, 2e-3), rng.normal(0, 2e-3)]
            t0, c0 = time.perf_counter(), time.process_time()
            ref = og.reference(om.mpc.nodes(tk), xk)
            st = om.mpc.step(xk, ref)
            t_orb.append(time.perf_counter() - t0)
            c_orb.append(time.process_time() - c0)
            parts_o.append(st.timings)
            fails += not st.ok
            ag.set_orbit_reference(ref)
            ta = tk + 36.0 * (k % 10)
            xa_noise = np.concatenate([rng.normal(0, 0.01, 3), rng.normal(0, 2e-5, 3)])
            t0, c0 = time.perf_counter(), time.process_time()
            aref, nodes = ag.reference(am.mpc.nodes(ta))
            am.set_nodes(nodes)
            xa = aref.x[0] + xa_noise
            sa = am.mpc.step(xa, aref)
            t_att.append(time.perf_counter() - t0)
            c_att.append(time.process_time() - c0)
            parts_a.append(sa.timings)
            fails += not sa.ok
            if k < min(steps, 10):  # the cvxpy baseline on the identical QPs
                for mpc, x0, r, tl, dl in ((om.mpc, xk, ref, qp_cvx_o, dev_o),
                                           (am.mpc, xa, aref, qp_cvx_a, dev_a)):
                    s, d = _qp_data(mpc, x0, r)
                    z, tc = _cvxpy_qp(d["H"], d["f"], d["lb"], d["ub"])
                    tl.append(tc)
                    zs = (s.du[:, mpc.free].reshape(-1) / mpc._zs)
                    dl.append(float(np.abs(zs - z).max() / max(1.0, np.abs(z).max())))
        res = {**_stats("orbit_step", t_orb), **_stats("attitude_step", t_att),
               **_stats("orbit_step_cpu", c_orb), **_stats("attitude_step_cpu", c_att),
               **_stats("orbit_qp", [p["qp"] for p in parts_o]),
               **_stats("attitude_qp", [p["qp"] for p in parts_a]),
               **_stats("orbit_qp_cvxpy", qp_cvx_o), **_stats("attitude_qp_cvxpy", qp_cvx_a),
               "orbit_linearize_median_s": float(np.median([p["linearize"] for p in parts_o])),
               "orbit_integrate_median_s": float(np.median([p["integrate"] for p in parts_o])),
               "orbit_condense_median_s": float(np.median([p["condense"] for p in parts_o])),
               "attitude_linearize_median_s": float(np.median([p["linearize"]
                                                               for p in parts_a])),
               "qp_failures": fails,
               "orbit_qp_max_rel_dev_vs_cvxpy": float(max(dev_o)),
               "attitude_qp_max_rel_dev_vs_cvxpy": float(max(dev_a))}
        res["orbit_speedup_vs_thesis_mean"] = THESIS["orbit_mpc_mean_s"] / res[
            "orbit_step_mean_s"]
        res["attitude_speedup_vs_thesis_mean"] = THESIS["attitude_mpc_mean_s"] / res[
            "attitude_step_mean_s"]
        res["orbit_cpu_speedup_vs_thesis_mean"] = THESIS["orbit_mpc_mean_s"] / res[
            "orbit_step_cpu_mean_s"]
        res["attitude_cpu_speedup_vs_thesis_mean"] = THESIS["attitude_mpc_mean_s"] / res[
            "attitude_step_cpu_mean_s"]
        res["orbit_qp_speedup_vs_cvxpy_median"] = res["orbit_qp_cvxpy_median_s"] / res[
            "orbit_qp_median_s"]
        res["attitude_qp_speedup_vs_cvxpy_median"] = res["attitude_qp_cvxpy_median_s"] / res[
            "attitude_qp_median_s"]
        out[solver] = res
        del other
    # the attitude step with the actuator-lag model (9 states, 4 RK4 substeps; DAQP), the
    # loop's ErosRunConfig(attitude_mpc_lag=True) instance
    og = OrbitGuidance(ast, a_ref, F4.C, F4.S, 4)
    om = OrbitMpc(ast, a_ref, MpcTuning(), F4.C, F4.S, 4)
    ag = AttitudeGuidance(ast, og)
    am = AttitudeMpc(ast, MpcTuning(actuator_lag=0.1), F2.C, F2.S, 2)
    t_lag, c_lag = [], []
    for k in range(steps + 1):
        tk = 360.0 * k
        ag.set_orbit_reference(og.reference(om.mpc.nodes(tk), _on_circle(x, ast.mu, a_ref, tk)))
        t0, c0 = time.perf_counter(), time.process_time()
        aref, nodes = ag.reference(am.mpc.nodes(tk))
        am.set_nodes(nodes)
        am.step(aref.x[0] + np.concatenate([rng.normal(0, 0.01, 3), rng.normal(0, 2e-5, 3)]),
                aref)
        if k:  # the first step compiles / sets the solver up
            t_lag.append(time.perf_counter() - t0)
            c_lag.append(time.process_time() - c0)
    out["daqp"].update({**_stats("attitude_lag_step", t_lag),
                        **_stats("attitude_lag_step_cpu", c_lag)})
    # the loop's path: one shared discretization per orbit-MPC period, ten steps inside it
    am = AttitudeMpc(ast, MpcTuning(actuator_lag=0.1), F2.C, F2.S, 2)
    n_att = round(om.mpc.dt / am.mpc.dt)
    t_per, c_per = [], []
    for k in range(steps + 1):
        tk = 360.0 * k
        ag.set_orbit_reference(og.reference(om.mpc.nodes(tk), _on_circle(x, ast.mu, a_ref, tk)))
        t0, c0 = time.perf_counter(), time.process_time()
        aref, nodes = ag.reference(am.mpc.nodes(tk, n_att - 1 + am.mpc.N))
        am.set_nodes(nodes)
        am.prepare(aref)
        for i in range(n_att):
            xa = aref.x[2 * am.mpc.M * i] + np.concatenate([rng.normal(0, 0.01, 3),
                                                            rng.normal(0, 2e-5, 3)])
            am.step_in(xa, i)
        if k:
            t_per.append(time.perf_counter() - t0)
            c_per.append(time.process_time() - c0)
    out["daqp"].update({**_stats("attitude_lag_period", t_per),
                        **_stats("attitude_lag_period_cpu", c_per),
                        **_stats("attitude_lag_step_in_loop_cpu",
                                 np.asarray(c_per) / n_att)})
    out["load_average_end"] = list(os.getloadavg())
    return out
