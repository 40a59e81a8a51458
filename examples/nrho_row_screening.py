"""Exact LOS-row screening for the impulsive robust QP (docs/BENCHMARKS.md, NRHO section).

What it shows: whether setting LOS rows aside makes the robust impulsive step faster while
keeping its plan. The soft program (4.47) has 123 impulse variables and 400 LOS rows.
DAQP adds violated rows one at a time; a row that is marked immutable and inactive (DAQP
sense bit 4) is never added.
Screening: at step ``k`` the rows whose slack under the previous plan shifted by one interval
exceeds ``threshold`` metres are set aside, the program is solved on the others, and the
returned point is checked against every row (one product ``C z``); if a set-aside row is
violated the program is solved again with all rows, starting from the working set found. The
result is the unique minimizer of the full program either way (a relaxation whose minimizer
is feasible for the full program is its minimizer), which the script checks against the
unscreened solve (``max dev``, in mm/s). ``oracle`` sets aside every row that is inactive at
the full program's optimum (not implementable: the best screening could do).

For the closed-loop states of robust realizations (seeds 1, 1000, 1001), each step is timed in
thread CPU with the preset's previous-step warm start.

    python examples/nrho_row_screening.py      # ~20 s CPU
"""

from __future__ import annotations

import time

import numpy as np

from proxops.estimation.disturbance import ExpWeightedDisturbanceEstimator
from proxops.scenarios.nrho.config import load_scenario
from proxops.scenarios.nrho.mission import model, simulate

IMMUTABLE = 4  # DAQP sense bit: the constraint cannot enter the working set


def recorded_steps(sc, mpc, seed: int) -> list[tuple]:
    """(k, state, estimate mean, covariance) of one robust closed loop (as the bench)."""
    c = sc.controller
    run = simulate(sc, "robust", seed)
    est = ExpWeightedDisturbanceEstimator(c.forgetting, 6, covariance=c.covariance_form)
    mean, cov, steps = np.zeros(6), np.zeros((6, 6)), []
    for k in range(c.n_intervals):
        if k >= 1:
            dx = run.x_nodes[k] - mpc.predict_next_node(k - 1, run.x_nodes[k - 1],
                                                        run.dv_cmd[k - 1])
            mean, cov = est.update(dx)
        steps.append((k, run.x_nodes[k].copy(), mean.copy(), cov.copy()))
    return steps


def replay(mpc, steps, mode, reference: dict | None = None) -> dict:
    """Solve every step ``k >= 1`` with screening ``mode`` (``None``, ``"oracle"`` or a
    threshold in m); returns CPU statistics, iterations, re-solves and the deviation."""
    nv = 3 * (mpc.settings.n_intervals + 1)
    ws, z_prev, cpu, iters, resolves, dev, sols = None, None, [], [], 0, [], {}
    for k, x, m, s in steps[1:]:
        be = mpc._backend(k, "soft")[0]
        f, lo, up = mpc._vectors(k, x, m, s, "soft", None, 0)
        C = be.rows_matrix
        c0 = time.thread_time()
        sense = np.zeros(nv + C.shape[0], dtype=np.intc) if ws is None else ws.copy()
        if mode == "oracle":
            slack = up - C @ reference[k]
            sense[nv:][(slack > 1e-6) & (sense[nv:] == 0)] |= IMMUTABLE
        elif mode is not None and z_prev is not None:
            slack = up - C @ np.concatenate([z_prev[3:], np.zeros(3)])  # shifted plan
            sense[nv:][(slack > mode) & (sense[nv:] == 0)] |= IMMUTABLE
        r = be.solve(f, lo, up, sense=sense)
        it = r.iterations
        if mode is not None and r.ok and np.any(C @ r.z - up > 1e-9 * (1 + np.abs(up).max())):
            resolves += 1  # a set-aside row is violated: all rows, from the working set found
            s2 = be.last_sense.copy()
            s2 &= ~IMMUTABLE
            r = be.solve(f, lo, up, sense=s2)
            it += r.iterations
        cpu.append(time.thread_time() - c0)
        iters.append(it)
        if r.ok:
            ws = be.last_sense.copy()
            ws &= ~IMMUTABLE
            z_prev = r.z
            sols[k] = r.z
            if reference is not None:
                dev.append(float(np.max(np.abs(r.z - reference[k]))))
    a = np.array(cpu) * 1e3
    return {"cpu_ms": (round(float(np.median(a)), 3), round(float(a.mean()), 3),
                       round(float(np.percentile(a, 90)), 3)),
            "iterations": round(float(np.mean(iters)), 1), "resolves": resolves,
            "max_dev_mm_s": max(dev) if dev else 0.0, "solutions": sols}


def main() -> None:
    # the full 123-variable program this measurement was made on (before eliminate_fixed)
    sc = load_scenario(overrides={"controller": {"eliminate_fixed": False}})
    mpc = model(sc).mpc
    for seed in (1, 1000, 1001):
        steps = recorded_steps(sc, mpc, seed)
        ref = replay(mpc, steps, None)
        print(f"seed {seed} no screening: CPU ms median / mean / p90 {ref['cpu_ms']}, "
              f"iterations {ref['iterations']}", flush=True)
        for mode in ("oracle", 0.5, 2.0, 10.0):
            r = replay(mpc, steps, mode, ref["solutions"])
            print(f"seed {seed} screening {mode}: CPU ms {r['cpu_ms']}, iterations "
                  f"{r['iterations']}, re-solves {r['resolves']} of {len(steps) - 1}, "
                  f"max dev {r['max_dev_mm_s']:.2g} mm/s", flush=True)


if __name__ == "__main__":
    main()
