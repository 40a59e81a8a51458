"""Continuous NRHO MPC: are the programs DAQP fails on (cycling, iteration limit) infeasible?

    python examples/nrho_failed_qp_feasibility.py 1000 1001 1002   # ~15 s CPU

What it shows: the seeds are run in sequence (robust, then non-robust, as a Monte Carlo worker
does) with the settings of the status campaigns of docs/RESULTS.md (the full program,
``eliminate_fixed = false``, each workspace's own warm start); for every step whose solve
failed, the same rows (``qp_data``) are given to HiGHS (``scipy.optimize.linprog``): the plain
feasibility LP, and the LP of the smallest uniform relaxation ``t >= 0`` of the inequality rows
(the continuity equalities kept) that makes them feasible. ``t > 0`` means the program DAQP
was given is infeasible, whatever status DAQP returned. Prints one JSON line per run.
"""

from __future__ import annotations

import json
import sys

import numpy as np
from scipy.optimize import linprog

from proxops.scenarios.nrho import load_scenario, simulate
from proxops.scenarios.nrho.mission import model


def min_relaxation(d: dict) -> tuple[int, float | None]:
    """HiGHS status of the feasibility LP of ``lower <= C z <= upper`` and the smallest ``t``
    with ``C z <= upper + t`` / ``C z >= lower - t`` on the inequality rows (equalities
    exact); ``None`` if that LP fails."""
    C, lo, hi = d["C"], d["lower"], d["upper"]
    eq = lo == hi
    up, dn = np.isfinite(hi) & ~eq, np.isfinite(lo) & ~eq
    A = np.vstack([C[up], -C[dn]])
    b = np.concatenate([hi[up], -lo[dn]])
    n = C.shape[1]
    plain = linprog(np.zeros(n), A_ub=A, b_ub=b, A_eq=C[eq], b_eq=hi[eq],
                    bounds=(None, None), method="highs")
    relax = linprog(np.r_[np.zeros(n), 1.0], A_ub=np.hstack([A, -np.ones((A.shape[0], 1))]),
                    b_ub=b, A_eq=np.hstack([C[eq], np.zeros((int(eq.sum()), 1))]),
                    b_eq=hi[eq], bounds=[(None, None)] * n + [(0, None)], method="highs")
    return int(plain.status), (float(relax.x[-1]) if relax.status == 0 else None)


def main(seeds: list[int]) -> list[dict]:
    """Run ``seeds`` and check every failed step; returns the printed records."""
    sc = load_scenario(None, "continuous", {"controller": {"eliminate_fixed": False,
                                                           "warm_start": "workspace"}})
    mpc = model(sc).mpc
    orig = mpc.plan
    failed: list[tuple] = []

    def logged(k, x, mean=None, cov=None, u_state=None):
        p = orig(k, x, mean, cov, u_state)
        if not p.ok:
            failed.append((k, x.copy(), mean, cov, u_state, p.attempts[-1]))
        return p

    mpc.plan = logged
    out = []
    try:
        for seed in seeds:
            for ctl in ("robust", "nominal"):
                failed.clear()
                r = simulate(sc, ctl, seed, record=False)
                steps = []
                for k, x, m, c, u, status in failed:
                    d = mpc.qp_data(k, x, m, c, u, kind="hard" if k == 0 else "soft")
                    lp, t = min_relaxation(d)
                    steps.append({"k": k, "daqp": status, "highs_feasibility_status": lp,
                                  "min_relaxation": None if t is None else round(t, 4)})
                rec = {"seed": seed, "controller": ctl,
                       "los_satisfied": r.metrics["los_satisfied"], "failed_steps": steps}
                out.append(rec)
                print(json.dumps(rec), flush=True)
    finally:
        del mpc.plan
    return out


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [1000, 1001, 1002])
