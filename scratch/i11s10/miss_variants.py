"""Terminal miss of chosen seeds under variants of the QP (one-off)."""
import sys, time
from dataclasses import replace
import numpy as np
from proxops.control.flatness.mpc import FlatnessMpc
from proxops.scenarios.rendezvous import load_scenario
from proxops.scenarios.rendezvous.mission import run_closed_loop
from proxops.scenarios.rendezvous.run import plan_from_file

cfg, plan_path = sys.argv[1], sys.argv[2]
seeds = [int(s) for s in sys.argv[3].split(",")]
sc = load_scenario(cfg, "cargo", overrides={"mpc": {"refit_end_slope": "clamped"}}); p = sc.problem
plan = plan_from_file(sc, plan_path).nlp.plan
variants = {
    "as run (clamped)": {},
    "QP back-off off": {"los_backoff_level": 0.0, "los_backoff_misalignment_deg": 0.0},
    "QP back-off k=1.5 (0.355, eps)": {"los_backoff_level": 0.02 + 1.5 * 0.05**0.5},
    "terminal cost only": {"terminal_attitude": "cost"},
    "no curvature rows": {"los_intersample_margin": False},
}
for name, ch in variants.items():
    mpc = FlatnessMpc(p, replace(sc.mpc, **ch))
    t0 = time.process_time(); res = []
    for s in seeds:
        r = run_closed_loop(p, plan, mpc, sc.mishaps, s, truth_rtol=sc.truth_rtol)
        res.append((r["terminal_position_error_m"], r["dv_mpc_m_s"], r["los_max_depth_m"], r["qp_failures"], r["qp_recoveries"]))
    a = np.array(res)
    print(f"{name:34s} pos {np.round(a[:,0],2).tolist()} dv {np.round(a[:,1],3).tolist()} exit {np.round(a[:,2],3).tolist()} fail {a[:,3].astype(int).tolist()} rec {a[:,4].astype(int).tolist()} cpu {time.process_time()-t0:.1f}", flush=True)
