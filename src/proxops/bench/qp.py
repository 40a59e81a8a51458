"""Benchmark of the robust-MPC-for-tracking QP (IBS paper Sec. 4.5): DAQP vs cvxpy and others.

:func:`run` builds the controller once (synthesis time reported), samples ``n_states`` states
from the feasible region (uniform in the bounding box of X, kept if in X and if the QP is
feasible), and times one full solve per state -- the per-step vector update F x, w + E x plus the
solver call, i.e. what :meth:`RobustMpcTracking.step` spends -- for

* ``daqp``: the condensed QP through a reusable ``daqp.Model`` (default backend), all states;
* ``osqp`` and ``clarabel``: the same condensed QP through their own APIs (setup once, update
  vectors), on the first ``n_other`` states;
* ``cvxpy_clarabel``: the uncondensed problem (states as variables, eqs. 63-70) written in cvxpy
  with a Parameter for x, compiled once, solved with Clarabel -- what a user would write first --
  on the first ``n_cvxpy`` states (it is ~1000x slower; the subset size is in the JSON).

Also reported: ``daqp_closed_loop`` (warm-started solves along closed-loop trajectories with
disturbances drawn from W), ratios ``<backend>.median_s / daqp.median_s`` and the maximum
absolute difference of each backend's solution z from DAQP's on the common states.

The problem comes from :func:`build_problem`: the IBS scenario (``proxops.scenarios.ibs_deorbit``:
X, U, model, tuning and the computed W) if importable, else the paper-like test case of
:mod:`proxops.control.tracking_example`; ``problem_source`` in the JSON says which (and
``w_half_widths`` gives W). Times are seconds; ``*_s`` keys are per solve.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from proxops.control.mpc_tracking import RobustMpcTracking, condense, synthesize_tracking
from proxops.control.tracking_example import TrackingCase, ibs_like_case
from proxops.validation import InputError

__all__ = ["build_problem", "ibs_tracking_case", "run", "sample_feasible_states"]


def ibs_tracking_case() -> TrackingCase:
    """The IBS scenario's controller problem at its initial tuning (metres and minutes).

    X, U and the model from :func:`proxops.scenarios.ibs_deorbit.build_design`, W from
    :func:`proxops.scenarios.ibs_deorbit.disturbance_set` (Sec. 4.4 sources), tuning (N, Q, R,
    T, lambda_t) from the scenario parameters.
    """
    from proxops.scenarios.ibs_deorbit import build_design, disturbance_set

    design = build_design()
    W = disturbance_set(design=design).W
    p = design.params
    return TrackingCase(design.model, design.X, design.U, W, N=int(p.horizon),
                        Q=np.diag(p.q_diag), R=np.diag(p.r_diag), T=np.diag(p.t_diag),
                        lambda_t=float(p.lambda_t))


def build_problem() -> tuple[TrackingCase, str]:
    """(case, source): the IBS scenario's problem (:func:`ibs_tracking_case`) if the scenario
    layer is importable and builds, else the paper-like test case
    :func:`proxops.control.tracking_example.ibs_like_case`."""
    try:
        return ibs_tracking_case(), "proxops.scenarios.ibs_deorbit (build_design, disturbance_set)"
    except Exception:  # the scenario layer is optional here (a lower layer never needs it)
        return ibs_like_case(), "proxops.control.tracking_example.ibs_like_case"


def sample_feasible_states(
    ctl: RobustMpcTracking, n_states: int, rng: np.random.Generator, max_tries: int = 200
) -> np.ndarray:
    """States uniform in the bounding box of X, kept if in X and the QP is feasible (DAQP)."""
    X = ctl.design.X
    box = X.bounding_box()
    out: list[np.ndarray] = []
    batch = max(256, n_states)
    for _ in range(max_tries):
        cand = rng.uniform(box.lo, box.hi, size=(batch, X.dim))
        cand = cand[X.contains(cand)]
        for x in cand:
            if ctl.solve(x).ok:
                out.append(x)
                if len(out) == n_states:
                    return np.array(out)
    raise InputError("n_states", n_states, f"only {len(out)} feasible states found")


def _time_solves(ctl: RobustMpcTracking, xs: np.ndarray) -> tuple[np.ndarray, list, int]:
    times = np.empty(len(xs))
    zs: list = []
    fails = 0
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for k, x in enumerate(xs):
            t0 = time.perf_counter()
            r = ctl.solve(x)
            times[k] = time.perf_counter() - t0
            zs.append(r.z)
            fails += not r.ok
    finally:
        if gc_was:
            gc.enable()
    return times, zs, fails


def _stats(times: np.ndarray, n: int, fails: int) -> dict[str, Any]:
    return {
        "median_s": float(np.median(times)),
        "p99_s": float(np.percentile(times, 99)),
        "mean_s": float(np.mean(times)),
        "max_s": float(np.max(times)),
        "n_states": int(n),
        "failures": int(fails),
    }


def _max_diff(za: list, zb: list) -> float:
    d = [float(np.max(np.abs(a - b))) for a, b in zip(za, zb) if a is not None and b is not None]
    return max(d) if d else float("nan")


def run(n_states: int = 10000, seed: int = 0, *, n_other: int = 2000,
        n_cvxpy: int = 500, note: Callable[[str], None] | None = None) -> dict:
    """Run the benchmark (module doc); return a JSON-ready dict.

    ``note``, if given, is called with a one-line description as each stage starts (the CLI
    prints it with the elapsed time, so a long benchmark is never silent).
    """
    note = note or (lambda _step: None)
    for name, v in (("n_states", n_states), ("n_other", n_other), ("n_cvxpy", n_cvxpy)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise InputError(name, v, "must be an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise InputError("seed", seed, "must be an integer")
    rng = np.random.default_rng(seed)
    note("building the problem and synthesizing the controller (sets, Omega_a)")
    case, source = build_problem()

    t0 = time.perf_counter()
    design = synthesize_tracking(case.A, case.B, case.X, case.U, case.W, case.N, case.Q,
                                 case.R, case.T, lambda_t=case.lambda_t)
    t_design = time.perf_counter() - t0
    qp = condense(design)
    synthesis_s = time.perf_counter() - t0
    ctl = RobustMpcTracking.from_design(design, qp=qp, backend="daqp")

    note(f"sampling {n_states} feasible states")
    xs = sample_feasible_states(ctl, n_states, rng)
    note(f"timing {len(xs)} DAQP solves")
    for x in xs[: min(200, len(xs))]:  # warm-up
        ctl.solve(x)
    t_d, z_d, f_d = _time_solves(ctl, xs)
    out: dict[str, Any] = {
        "problem_source": source,
        "w_half_widths": [float(v) for v in getattr(case.W, "radius", [])],
        "n_states": int(n_states),
        "seed": int(seed),
        "sampling": "uniform in the bounding box of X, kept if in X and the QP is feasible",
        "timing": "wall time of one solve(x): F x, w + E x and the solver call",
        "synthesis_s": float(synthesis_s),
        "synthesis_breakdown_s": {**{k: float(v) for k, v in design.timings.items()},
                                  "design_total": float(t_design),
                                  "condense_and_reduce": float(synthesis_s - t_design)},
        "qp": {
            "n_z": int(qp.n_z),
            "n_theta": int(design.n_theta),
            "horizon": int(design.N),
            "rows_full": int(qp.n_rows_full),
            "rows_reduced": int(qp.G.shape[0]),
            "general_rows": int(qp.C.shape[0]),
            "bounded_vars": int(qp.lb.size),
            "omega_a_rows": int(design.omega_a.n_constraints),
        },
        "daqp": _stats(t_d, len(xs), f_d),
    }

    n_o = min(n_other, len(xs))
    for name in ("osqp", "clarabel"):
        note(f"timing {n_o} {name.upper() if name == 'osqp' else 'Clarabel'} solves")
        c = RobustMpcTracking.from_design(design, qp=qp, backend=name)
        for x in xs[: min(20, n_o)]:
            c.solve(x)
        t_b, z_b, f_b = _time_solves(c, xs[:n_o])
        out[name] = _stats(t_b, n_o, f_b)
        out[name]["max_abs_diff_vs_daqp"] = _max_diff(z_d[:n_o], z_b)

    n_c = min(n_cvxpy, len(xs))
    note(f"compiling the cvxpy model, then timing {n_c} cvxpy + Clarabel solves")
    ctl.cvxpy_problem()  # compile once (the Parameter problem)
    ctl.cvxpy_reference(xs[0], solver="CLARABEL", verbose=False)
    times = np.empty(n_c)
    z_c: list = []
    fails = 0
    for k, x in enumerate(xs[:n_c]):
        t0 = time.perf_counter()
        z, _, _status = ctl.cvxpy_reference(x, solver="CLARABEL", verbose=False)
        times[k] = time.perf_counter() - t0
        z_c.append(z)
        fails += z is None
    out["cvxpy_clarabel"] = _stats(times, n_c, fails)
    out["cvxpy_clarabel"]["note"] = (
        f"uncondensed cvxpy model with a Parameter for x, compiled once, Clarabel default "
        f"tolerances; timed on the first {n_c} of the {len(xs)} states"
    )
    out["cvxpy_clarabel"]["max_abs_diff_vs_daqp"] = _max_diff(z_d[:n_c], z_c)
    # correctness: the same cvxpy model at tight Clarabel tolerances (1e-10) vs DAQP
    n_t = min(100, len(xs))
    note(f"cvxpy at tight tolerances on {n_t} states, then 20 closed-loop trajectories")
    z_t = [ctl.cvxpy_reference(x)[0] for x in xs[:n_t]]
    out["daqp_vs_cvxpy_tight"] = {"max_abs_diff": _max_diff(z_d[:n_t], z_t), "n_states": n_t}

    # closed loop: warm-started solves along disturbed trajectories (the controller's real use)
    W = case.W
    r = np.asarray(getattr(W, "radius", np.zeros(case.A.shape[0])))
    cl_times: list[float] = []
    n_fb = 0
    for x0 in xs[: min(20, len(xs))]:
        ctl.reset()
        x = x0
        for _ in range(100):
            t0 = time.perf_counter()
            u, info = ctl.step(x)
            cl_times.append(time.perf_counter() - t0)
            n_fb += info.fallback
            w = r * (rng.choice([-1.0, 1.0], size=r.size) if rng.random() < 0.5
                     else rng.uniform(-1.0, 1.0, size=r.size))
            x = case.A @ x + case.B @ u + w
    out["daqp_closed_loop"] = _stats(np.array(cl_times), len(cl_times), n_fb)
    out["daqp_closed_loop"]["note"] = "step(x) along 20 trajectories of 100 steps, w from W"

    med = out["daqp"]["median_s"]
    out["ratios"] = {
        f"{k}_median_over_daqp": out[k]["median_s"] / med
        for k in ("cvxpy_clarabel", "osqp", "clarabel")
    }
    out["ratios"]["cvxpy_clarabel_p99_over_daqp_p99"] = (
        out["cvxpy_clarabel"]["p99_s"] / out["daqp"]["p99_s"]
    )
    out["max_abs_diff_between_backends"] = max(
        out[k]["max_abs_diff_vs_daqp"] for k in ("osqp", "clarabel", "cvxpy_clarabel")
    )
    out["targets"] = {
        "daqp_median_s_max": 60e-6,
        "daqp_p99_s_max": 300e-6,
        "synthesis_s_max": 30.0,
        "met": bool(med <= 60e-6 and out["daqp"]["p99_s"] <= 300e-6 and synthesis_s <= 30.0),
    }
    return out
