"""Rate at t_N after k zero-increment shifts, for refit variants (one-off)."""
import sys
import numpy as np
from proxops.scenarios.rendezvous import load_scenario
from proxops.control.flatness.warm_start import solve_lp, convert_to_thruster_plan, Plan
from proxops.scenarios.rendezvous.run import plan_from_file
from proxops.astro.reaction_wheels import body_rate_from_mrp

veh = sys.argv[1]; cfg = sys.argv[2] if len(sys.argv) > 2 and sys.argv[2] != "-" else None
sc = load_scenario(cfg, veh); p = sc.problem
if len(sys.argv) > 3:
    plan = plan_from_file(sc, sys.argv[3]).nlp.plan
else:
    plan = convert_to_thruster_plan(p, solve_lp(p))
B = p.basis; sp = p.spline; N = p.N
nodes = np.arange(N + 1) * p.dt
K0, K1, K2 = B["node"], B["node_d"], B["node_dd"]

def fit(sig, rates, j, variant):
    A = B["refit"].copy(); rhs = np.zeros((p.n_coeffs, 3)); rhs[:N + 1] = sig
    rhs[N + 1] = rates[0]; rhs[N + 3] = rates[1]
    if 0 < j < N and variant != "free":
        if variant == "A":      # end sigma_ddot row -> sigma_dot(t_N) = 0
            A[N + 4] = K1[j]
        elif variant == "B":    # both end rows -> sigma_dot(t_N) = sigma_ddot(t_N) = 0
            A[N + 2] = K1[j]; A[N + 4] = K2[j]
        elif variant == "C":    # end sigma_dot row -> sigma_dot(t_N) = 0
            A[N + 2] = K1[j]
        elif variant == "D":    # tail node t_{N+1} value -> sigma_dot(t_N) = 0
            A[j + 1] = K1[j]; rhs[j + 1] = 0.0
        elif variant == "H" and j + 2 <= N:    # t_{N+1}, t_{N+2} -> sigma_dot, sigma_ddot(t_N) = 0
            A[j + 1] = K1[j]; rhs[j + 1] = 0.0; A[j + 2] = K2[j]; rhs[j + 2] = 0.0
        elif variant == "H":
            A[j + 1] = K1[j]; rhs[j + 1] = 0.0
    return np.linalg.solve(A, rhs)

def rate_deg(c, j):
    s, sd = K0[j] @ c, K1[j] @ c
    z = (np.zeros(1),) * 3
    w, _ = body_rate_from_mrp(tuple(s[:, None]), tuple(sd[:, None]), z)
    return float(np.degrees(np.linalg.norm(np.array(w).ravel())))

def wheel_peak(c):
    from proxops.scenarios.rendezvous.run import wheel_profile
    H, Hd = wheel_profile(p, Plan(np.zeros((p.vehicle.thrusters.n, N + 1)), c))
    return float(np.abs(H).max() / p.vehicle.wheels.h_max[0]), float(np.abs(Hd).max() / p.vehicle.wheels.hdot_max[0])

for variant in ("free", "A", "D", "H"):
    c = plan.c.copy(); out = []
    for k in range(1, N):
        sig = np.empty((N + 1, 3)); sig[:-1] = (K0 @ c)[1:]; sig[-1] = p.sigmaf
        rates = (K1[1] @ c, K2[1] @ c)
        c = fit(sig, rates, N - k, variant)
        out.append(rate_deg(c, N - k))
    # attitude at t_N and max deviation of the shifted plan from the original over [t_{N-1}, t_N]
    tailerr = float(np.abs(K0[2] @ c - p.sigmaf).max())
    print(variant, "tail node err", tailerr, "rate at t_N after 1/2/3/19 shifts [deg/s]:", [round(out[i], 4) for i in (0, 1, 2, N - 2)],
          "sigma(t_N) err", float(np.abs(K0[1] @ c - p.sigmaf).max()), "wheel peak/limit (H, Hdot) last window", wheel_peak(c))


print("condition number of the refit system per window node j of t_N = 1..N-1")
for variant in ("free", "A", "D", "H"):
    cs = []
    for j in range(1, N):
        A = B["refit"].copy()
        if variant == "A":
            A[N + 4] = K1[j]
        elif variant != "free":
            A[j + 1] = K1[j]
        if variant == "H" and j + 2 <= N: A[j + 2] = K2[j]
        cs.append(np.linalg.cond(A))
    print(variant, ["%.1e" % x for x in cs])
