"""Where the impulsive dV level comes from (thesis Sec. 4.5.2; docs/RESULTS.md, ch. 4).

The thesis's mean sums of L1 impulses are 0.4745 (robust) / 0.4312 m/s (non-robust) with
mishaps; the preset's open-loop plan (4.44) alone, without mishaps, needs 0.444 m/s.

What it shows: one targeted computation per candidate reading of the scenario (notes
9.5-9.7), each reporting

* ``open_loop_l1`` / ``open_loop_l2``: sum of the L1 / L2 norms of the k = 0 plan (the
  thesis's energy cost ``sum dV'dV`` with the LOS rows and ``x(t_N) = x_f``);
* ``lp_l1_min``: the smallest sum of L1 norms any plan meeting the same LOS rows, box and
  terminal equality can have (a linear program, HiGHS): a lower bound for every controller
  on that geometry; ``lp_l1_min_no_los`` the same without the LOS rows;
* ``energy_no_los_l1``: the L1 sum of the energy-optimal plan without the LOS rows (least
  norm on the terminal equality): what the cone adds to the plan is the difference;
* ``closed_nominal_no_mishaps`` / ``closed_robust_no_mishaps``: the closed loop of seed
  1000 on the nonlinear truth with every mishap set to zero.

``--scan`` instead solves the open-loop plan for target start epochs around the perilune.

    python examples/nrho_dv_candidates.py            # every candidate (~20 s CPU)
    python examples/nrho_dv_candidates.py --scan     # the epoch scan (~10 s CPU)
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from scipy.optimize import linprog

from proxops.scenarios.nrho.config import load_scenario
from proxops.scenarios.nrho.mission import model, simulate

NO_MISHAPS = {"mishaps": {"misalignment_bias_deg": [0.0, 0.0, 0.0],
                          "misalignment_sigma_deg": 0.0, "additive_bias_halfwidth_m_s": 0.0,
                          "additive_sigma_m_s": 0.0}}

CANDIDATES: dict[str, dict] = {
    "preset": {},
    "rho_f = [2, 0, 0] m (ch. 3)": {"controller": {"rho_f_m": [2.0, 0.0, 0.0]}},
    "n_los = 1": {"controller": {"n_los": 1}},
    "n_los = 5": {"controller": {"n_los": 5}},
    "period 29.530589 / 4 d (mean synodic month)": {"orbit": {"period_days": 29.530589 / 4}},
    "prose LVLH axes": {"orbit": {"lvlh_j_axis": "momentum"}},
    "start 0.4975 of the period (26 min before perilune)": {"orbit": {"start": "0.4975"}},
    "start 0.5025 of the period (26 min after perilune)": {"orbit": {"start": "0.5025"}},
}


def _merge(a: dict, b: dict) -> dict:
    out = {k: dict(v) for k, v in a.items()}
    for k, v in b.items():
        out.setdefault(k, {}).update(v)
    return out


def open_loop(overrides: dict) -> dict[str, float]:
    """The k = 0 plan of the scenario and the two LP bounds on its geometry."""
    sc = load_scenario(None, "impulsive", overrides)
    mpc = model(sc).mpc
    dv = mpc.plan(0, sc.x0).control
    q = mpc.qp_data(0, sc.x0, kind="hard")  # impulses in mm/s
    C, lo, up = q["C"], q["lower"], q["upper"]
    eq = np.isfinite(lo) & (np.abs(up - lo) < 1e-12)  # the terminal equality rows
    n = C.shape[1]
    # L1 norm as an LP: z = z+ - z-, min sum(z+ + z-), 0 <= z+-  <= dV_bar
    bounds = [(0.0, q["ub"][i % n]) for i in range(2 * n)]
    a_eq = np.hstack([C[eq], -C[eq]])
    lp = linprog(np.ones(2 * n), A_ub=np.hstack([C[~eq], -C[~eq]]), b_ub=up[~eq],
                 A_eq=a_eq, b_eq=up[eq], bounds=bounds, method="highs")
    lp0 = linprog(np.ones(2 * n), A_eq=a_eq, b_eq=up[eq], bounds=bounds, method="highs")
    z = np.linalg.lstsq(C[eq], up[eq], rcond=None)[0]  # least norm: min |z|^2, E z = e
    return {"open_loop_l1": float(np.abs(dv).sum()),
            "open_loop_l2": float(np.linalg.norm(dv, axis=1).sum()),
            "lp_l1_min": float(lp.fun) * 1e-3 if lp.status == 0 else float("nan"),
            "lp_l1_min_no_los": float(lp0.fun) * 1e-3 if lp0.status == 0 else float("nan"),
            "energy_no_los_l1": float(np.abs(z).sum()) * 1e-3}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scan", action="store_true", help="open-loop dV against the start epoch")
    args = ap.parse_args()
    if args.scan:
        for f in (0.48, 0.485, 0.49, 0.495, 0.4975, 0.5, 0.5025, 0.505, 0.51, 0.515, 0.52):
            r = open_loop({"orbit": {"start": repr(f)}})
            print(json.dumps({"start": f, "hours_from_perilune": round((f - 0.5) * 177.0, 3),
                              "open_loop_l1": round(r["open_loop_l1"], 4),
                              "open_loop_l2": round(r["open_loop_l2"], 4)}), flush=True)
        return
    for name, over in CANDIDATES.items():
        t0 = time.process_time()
        r = {k: round(v, 4) for k, v in open_loop(over).items()}
        for ctrl in ("nominal", "robust"):
            run = simulate(load_scenario(None, "impulsive", _merge(over, NO_MISHAPS)), ctrl, 1000)
            r[f"closed_{ctrl}_no_mishaps"] = round(float(run.metrics["dv_l1_m_s"]), 4)
        r["cpu_s"] = round(time.process_time() - t0, 1)
        print(json.dumps({name: r}), flush=True)


if __name__ == "__main__":
    main()
