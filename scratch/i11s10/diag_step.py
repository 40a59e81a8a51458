"""Feasibility of the QP at step K of one realization, with rows switched off (one-off).
usage: diag_step.py CONFIG PLAN SEED K [mishap-free: 0|1]"""
import sys, time
from dataclasses import replace
import numpy as np
from proxops.control.flatness.mpc import FlatnessMpc
from proxops.scenarios.rendezvous import load_scenario, Mishaps
from proxops.scenarios.rendezvous.mission import run_closed_loop
from proxops.scenarios.rendezvous.run import plan_from_file

cfg, plan_path, seed, K = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
free = len(sys.argv) > 5 and sys.argv[5] == "1"
sc = load_scenario(cfg, "cargo"); p = sc.problem
plan = plan_from_file(sc, plan_path).nlp.plan

class Stop(Exception):
    pass

class Capture(FlatnessMpc):
    def shift(self, plan, rates, sigma=None, k=None):
        self.prev = (plan, rates, sigma, k)
        return super().shift(plan, rates, sigma, k=k)

    def step(self, k, x_k, att, ref):
        if k == K:
            self.cap = (x_k, att, ref)
            raise Stop
        st = super().step(k, x_k, att, ref)
        print("step", k, st.ok, st.status, flush=True)
        return st

cap = Capture(p, sc.mpc)
try:
    run_closed_loop(p, plan, cap, Mishaps() if free else sc.mishaps, seed, truth_rtol=sc.truth_rtol)
except Stop:
    pass
x, att, ref = cap.cap
# the measured state against the plan's own node state at t_K
d = p.lvlh_impulses(plan.dv, p.basis["node"] @ plan.c)
xs = p.states(d.ravel())
xplan = xs[K * p.n_los - 1]
print("state - plan at t_K:", np.round(x - xplan, 4), "margins meas", np.round(p.los.margins(x[None, :3])[0], 3),
      "plan", np.round(p.los.margins(xplan[None, :3])[0], 3))
variants = {
    "as configured": {},
    "no curvature rows": {"los_intersample_margin": False},
    "terminal cost only": {"terminal_attitude": "cost"},
    "no back-off in QP": {"los_backoff_level": 0.0, "los_backoff_misalignment_deg": 0.0},
    "back-off first interval": {"los_backoff_scope": "first_interval"},
    "dc_max 1": {"dc_max": 1.0},
    "no recovery": {"infeasible_recovery": "none"},
    "clarabel": {"backend": "clarabel", "infeasible_recovery": "none"},
    "back-off + curv off, at_rest": {"los_backoff_level": 0.0, "los_backoff_misalignment_deg": 0.0, "los_intersample_margin": False},
}
variants["pinned"] = {"terminal_attitude": "pinned"}
variants["at_rest + clamped refit"] = {"refit_end_slope": "clamped"}
variants["pinned + clamped refit"] = {"refit_end_slope": "clamped", "terminal_attitude": "pinned"}
pl, rates, sg, kk = cap.prev
jN = p.N - K
print("reference rate at t_N [MRP/s]:", np.round(p.basis["node_d"][jN] @ ref.c, 5))
for name, ch in variants.items():
    m = FlatnessMpc(p, replace(sc.mpc, **ch))
    r = m.shift(pl, rates, sg, k=kk) if "refit_end_slope" in ch else ref
    t0 = time.process_time()
    st = m.step(K, x, att, r)
    print(f"{name:32s} ok={st.ok} status={st.status[:70]} cpu={time.process_time()-t0:.2f}s", flush=True)
