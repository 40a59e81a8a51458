"""Short closed-loop diagnostics of the IBS station keeping (issue 10: cold gas and firings).

What it shows: for each variant (a JSON object of parameter overrides on the ``quick``
preset, 840 km, lidar and beam noise, seed 1) it runs ``steps`` control steps and prints one
JSON line: cold-gas firings (radial, out of plane) and fuel, the ion fuel, the standard
deviation of the estimation error ``x_ctrl - x`` (what the MPC sees minus the truth), the
true state's mean and spread, the filter gain's diagonal and guaranteed error bound, W, the
largest controller-visible mismatch over W, instants outside X, QP fallbacks, the target's
largest rate and its angular momentum at the end over the initial one.

Run: ``python examples/ibs_navigation_diagnostics.py STEPS '{}' '{"navigation": "raw"}'
'{"w_drag_axes": "norm", "navigation_q_scale": 1.0}' ...`` (~6 s of CPU per day of 720
steps and variant). The numbers of docs/RESULTS.md (issue 10, session 3) come from it.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from proxops.scenarios.ibs_deorbit.config import load_scenario
from proxops.scenarios.ibs_deorbit.mission import IbsMission


def run(steps: int, **overrides: object) -> dict:
    """One variant: ``steps`` control steps of the ``quick`` preset with ``overrides``."""
    t0 = time.process_time()
    m = IbsMission(load_scenario(preset="quick", overrides={
        "parameters": overrides, "simulation": {"record_every": 1}}))
    tun = m.tuning
    nav = tun.disturbances.navigation
    h0 = np.linalg.norm(m.target_momentum_clvlh())
    for _ in range(steps):
        m.step()
    d = m.recorder.as_dict(copy=False)
    x, xc = np.asarray(d["x"]), np.asarray(d["x_ctrl"])
    c = m.counters
    cg = float(c.fuel_cg_kg.sum())
    out = {
        "overrides": overrides, "steps": steps, "firings": c.firings.tolist(),
        "cold_gas_kg": c.fuel_cg_kg.tolist(), "ion_kg": c.fuel_ion_kg,
        "cold_gas_share_pct": 100.0 * cg / (cg + c.fuel_ion_kg),
        "est_error_std": np.round((xc - x).std(axis=0), 5).tolist(),
        "x_mean": np.round(x.mean(axis=0), 5).tolist(),
        "x_std": np.round(x.std(axis=0), 5).tolist(),
        "W": np.round(tun.disturbances.W.radius, 4).tolist(),
        "w_usage_max": float(c.w_usage_max.max()), "outside_x": c.outside_x,
        "qp_fallbacks": c.qp_fallbacks, "max_rate_deg_s": c.max_rate_deg_s,
        "H_end_over_H0": float(np.linalg.norm(m.target_momentum_clvlh()) / h0),
        "cpu_s": time.process_time() - t0,
    }
    if nav is not None:
        out["L_diag"] = np.round(np.diag(nav.L), 4).tolist()
        out["E"] = np.round(nav.e_sup, 4).tolist()
    print(json.dumps(out), flush=True)
    return out


def main(argv: list[str]) -> list[dict]:
    """Run each variant of ``argv[1:]`` for ``argv[0]`` steps (default 720, one day)."""
    n = int(argv[0]) if argv else 720
    return [run(n, **json.loads(arg)) for arg in argv[1:] or ["{}"]]


if __name__ == "__main__":
    main(sys.argv[1:])
