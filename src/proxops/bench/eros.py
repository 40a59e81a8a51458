"""Benchmark of the Eros navigation (``proxops bench eros --json``; thesis Table 6.13).

Times, as median / max over ``repeats`` calls after a warm-up:

* one orbit-UKF step of the navigation default (``NavigationConfig``: degree 6, 51 states,
  103 sigma points, the RK4 process; prediction + update with 3 landmarks; the thesis's
  27-state Euler step is ``orbit_ukf_step_by_degree["n4_euler"]``) and one attitude-UKF step
  (14 states), both the compiled fused steps used by the scenario;
* in the same run, the generic :class:`~proxops.estimation.ukf.UnscentedKalmanFilter`
  (numpy linear algebra in Python, same compiled process/measurement batches) as baseline;
* the same fused orbit step with the estimated degree 4, 5, 6 (27, 38, 51 states) and the
  forward-Euler or RK4 process (``orbit_ukf_step_by_degree``: the cost of
  ``NavigationConfig.n_orbit_filter`` and ``FilterTuning.orbit_process``);
* one truth step of 3.6 s (15x15 gravity, Sun, SRP, five-mass torque, DOP853 rtol 1e-10);
* the degree-15 SH acceleration, compiled, and the same code interpreted by numpy
  (``py_func``, with the kernels it calls interpreted too) as the plain-numpy baseline.

Thesis (hardware and language unstated): orbit UKF 0.0698 s, attitude UKF 0.0482 s (mean).
Targets: <= 0.7 ms and <= 0.5 ms (100x faster).
"""

from __future__ import annotations

import os
import time
from contextlib import contextmanager
from typing import Any

import numpy as np

__all__ = ["THESIS", "run"]

THESIS = {"orbit_ukf_mean_s": 0.0698, "orbit_ukf_max_s": 0.1171,
          "attitude_ukf_mean_s": 0.0482, "attitude_ukf_max_s": 0.0827}


def _time(fn, repeats: int) -> dict[str, float]:
    fn()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    a = np.array(ts)
    return {"median_s": float(np.median(a)), "max_s": float(a.max()),
            "mean_s": float(a.mean()), "n": int(a.size)}


@contextmanager
def _interpreted(module: Any, names: tuple[str, ...]):
    """The kernels ``names`` of ``module`` interpreted (their ``py_func``) while inside: the
    plain-numpy baseline of a compiled function whose ``py_func`` calls them (session 12 made
    ``sh_acceleration`` a wrapper of ``sh_acceleration_into``, whose compiled code its
    ``py_func`` alone would still run). Compiled callers keep their compiled code."""
    saved = {n: getattr(module, n) for n in names}
    try:
        for n, fn in saved.items():
            setattr(module, n, fn.py_func)
        yield
    finally:
        for n, fn in saved.items():
            setattr(module, n, fn)


def run(repeats: int = 200) -> dict[str, Any]:
    """Time the pieces; returns the JSON-ready result."""
    from proxops.astro import gravity_sh
    from proxops.astro.gravity_sh import sh_acceleration
    from proxops.astro.mee import rtn_dcm, rv_from_mee
    from proxops.astro.mrp import mrp_from_dcm
    from proxops.astro.smallbody import ErosModel, PointMassSpacecraft, asteroid_dcm
    from proxops.estimation.eros_filters import (
        ORBIT_PROCESS_MODES,
        AttitudeFilter,
        FilterTuning,
        OrbitFilter,
        g_orb_batch,
    )
    from proxops.scenarios.eros.config import NavigationConfig
    from proxops.sim.truth.eros import ErosTruth

    eros = ErosModel()
    sc = PointMassSpacecraft()
    mu, Re, wA = eros.mu, eros.gravity.radius, eros.omega
    mee = np.array([34e3, 0.0, 0.0, 1.0, 0.0, 0.0])
    r, v = rv_from_mee(mee, mu)
    s_bi = mrp_from_dcm(rtn_dcm(r, v))
    R_IA = asteroid_dcm(36.0, wA, 0.0)
    lmk = R_IA @ (0.4 * r) + np.array([[0, 0, 0], [400.0, 0, 0], [0, -500.0, 300.0]])
    lmk = np.ascontiguousarray(lmk)

    nav = NavigationConfig()  # the navigation default's orbit filter (degree, process)

    def orbit_filter():
        f = OrbitFilter(mee, mu, Re, wA, 0.0, nav.tuning, n_max=nav.n_orbit_filter)
        z = g_orb_batch(f.x[None, :], 36.0, lmk, s_bi, 0.3, 75.8e-6, mu, wA, 0.0, 0.5)[0]
        return f, z + 0.3

    fo, zo = orbit_filter()
    u = np.zeros(3)
    res: dict[str, Any] = {"thesis": THESIS, "repeats": repeats,
                           "cpu_count": os.cpu_count(),
                           "load_average": list(os.getloadavg())}

    def orb_fast():
        fo.ukf.x[:6] = mee
        fo.ukf.P = P0o.copy()
        fo.step(0.0, 36.0, u, zo, lmk, s_bi)

    P0o = fo.ukf.P.copy()
    res["orbit_ukf_step"] = {"states": fo.n, "degree": nav.n_orbit_filter,
                             "process": nav.tuning.orbit_process, **_time(orb_fast, repeats)}
    fg, _ = orbit_filter()

    def orb_generic():
        fg.ukf.x[:6] = mee
        fg.ukf.P = P0o.copy()
        fg.predict(0.0, 36.0, u)
        fg.update(36.0, zo, lmk, s_bi)

    res["orbit_ukf_step_generic_numpy"] = _time(orb_generic, max(repeats // 4, 10))

    # the fused orbit step by estimated degree n (states (n + 1)^2 + 2, 2 x states + 1 sigma
    # points) and process integration (FilterTuning.orbit_process; RK4: four field
    # evaluations per sigma point instead of one)
    by_degree: dict[str, Any] = {}
    for deg in (4, 5, 6):
        for proc in ORBIT_PROCESS_MODES:
            fd = OrbitFilter(mee, mu, Re, wA, 0.0, FilterTuning(orbit_process=proc),
                             n_max=deg)
            Pd = fd.ukf.P.copy()

            def orb_deg(fd=fd, Pd=Pd):
                fd.ukf.x[:6] = mee
                fd.ukf.P = Pd.copy()
                fd.step(0.0, 36.0, u, zo, lmk, s_bi)

            by_degree[f"n{deg}_{proc}"] = {"states": fd.n,
                                           **_time(orb_deg, max(repeats // 2, 10))}
    res["orbit_ukf_step_by_degree"] = by_degree

    w0 = np.array([0.0, 0.0, 1.06e-4])
    args = (sc.inertia, sc.offsets_B, sc.masses, mu, Re, wA, 0.0)
    fa = AttitudeFilter(s_bi, w0, *args)
    fb = AttitudeFilter(s_bi, w0, *args)
    P0a = fa.ukf.P.copy()
    zg = w0 + 2.4e-5

    def att_fast():
        fa.ukf.x[:3] = s_bi
        fa.ukf.P = P0a.copy()
        fa.step(0.0, 3.6, r, np.zeros(3), s_bi, zg)

    def att_generic():
        fb.ukf.x[:3] = s_bi
        fb.ukf.P = P0a.copy()
        fb.predict(0.0, 3.6, r, np.zeros(3))
        fb.update(s_bi, zg)

    res["attitude_ukf_step"] = _time(att_fast, repeats)
    res["attitude_ukf_step_generic_numpy"] = _time(att_generic, max(repeats // 4, 10))

    truth = ErosTruth(eros, sc, rtol=1e-10)
    y0 = truth.initial_state(mee)
    state = {"y": y0, "t": 0.0}

    def truth_step():
        state["y"] = truth.step(state["t"], state["y"], state["t"] + 3.6, u, np.zeros(3))
        state["t"] += 3.6

    res["truth_step_3p6s"] = _time(truth_step, repeats)
    C, S = eros.gravity.C, eros.gravity.S
    rA = R_IA @ r
    res["sh_acceleration_deg15"] = _time(lambda: sh_acceleration(rA, mu, Re, C, S, 0, 15),
                                         repeats * 10)
    with _interpreted(gravity_sh, ("sh_acceleration_into", "solid_harmonics_into")):
        res["sh_acceleration_deg15_numpy"] = _time(
            lambda: sh_acceleration.py_func(rA, mu, Re, C, S, 0, 15), max(repeats // 4, 10))
    ratio = {
        # thesis mean over our median: on a loaded machine our mean is dominated by
        # preemption of the process (see load_average), the median by the work itself
        "orbit_ukf_thesis_mean_over_our_median": THESIS["orbit_ukf_mean_s"]
        / res["orbit_ukf_step"]["median_s"],
        "attitude_ukf_thesis_mean_over_our_median": THESIS["attitude_ukf_mean_s"]
        / res["attitude_ukf_step"]["median_s"],
        "orbit_ukf_thesis_mean_over_our_mean": THESIS["orbit_ukf_mean_s"]
        / res["orbit_ukf_step"]["mean_s"],
        "attitude_ukf_thesis_mean_over_our_mean": THESIS["attitude_ukf_mean_s"]
        / res["attitude_ukf_step"]["mean_s"],
        "orbit_ukf_generic_over_fused": res["orbit_ukf_step_generic_numpy"]["median_s"]
        / res["orbit_ukf_step"]["median_s"],
        "attitude_ukf_generic_over_fused": res["attitude_ukf_step_generic_numpy"]["median_s"]
        / res["attitude_ukf_step"]["median_s"],
        "sh_numpy_over_compiled": res["sh_acceleration_deg15_numpy"]["median_s"]
        / res["sh_acceleration_deg15"]["median_s"],
    }
    res["ratios"] = ratio
    res["targets_met"] = {"orbit_ukf_le_0.7ms": res["orbit_ukf_step"]["median_s"] <= 0.7e-3,
                          "attitude_ukf_le_0.5ms":
                              res["attitude_ukf_step"]["median_s"] <= 0.5e-3}
    return res
