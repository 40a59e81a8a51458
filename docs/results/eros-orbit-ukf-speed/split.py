"""Split of one compiled orbit-UKF step (degree n, Euler/RK4) by stage; process_time medians."""
import sys, time
import numpy as np
from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.mrp import mrp_from_dcm
from proxops.astro.smallbody import ErosModel, asteroid_dcm
from proxops.estimation import eros_filters as ef

deg = int(sys.argv[1]) if len(sys.argv) > 1 else 6
rk4 = (sys.argv[2] if len(sys.argv) > 2 else "rk4") == "rk4"
N = int(sys.argv[3]) if len(sys.argv) > 3 else 400
eros = ErosModel()
mu, Re, wA = eros.mu, eros.gravity.radius, eros.omega
mee = np.array([34e3, 0.0, 0.0, 1.0, 0.0, 0.0])
r, v = rv_from_mee(mee, mu)
s_bi = mrp_from_dcm(rtn_dcm(r, v))
R_IA = asteroid_dcm(36.0, wA, 0.0)
lmk = np.ascontiguousarray(R_IA @ (0.4 * r) + np.array([[0, 0, 0], [400.0, 0, 0], [0, -500.0, 300.0]]))
f = ef.OrbitFilter(mee, mu, Re, wA, 0.0, ef.FilterTuning(orbit_process="rk4" if rk4 else "euler"), n_max=deg)
z = ef.g_orb_batch(f.x[None, :], 36.0, lmk, s_bi, 0.3, 75.8e-6, mu, wA, 0.0, 0.5)[0] + 0.3
w = f.ukf.weights
x, P, Q = f.ukf.x.copy(), f.ukf.P.copy(), f.ukf.Q.copy()
u = np.zeros(3)
Rd = np.concatenate([np.full(6, 0.25 + 1 / 12), np.full(3, 25.0)])
try:  # the new code; the session's starting code (PYTHONPATH=results/s12/base/src) has no fused kernel
    from proxops.estimation.eros_orbit_process import f_orb_batch_rk4_fused
except ImportError:
    f_orb_batch_rk4_fused = ef.f_orb_batch_rk4
proc = f_orb_batch_rk4_fused if rk4 else ef.f_orb_batch


def med(fn, n=N):
    fn()
    ts = []
    for _ in range(n):
        t0 = time.process_time()
        fn()
        ts.append(time.process_time() - t0)
    # process_time resolution is coarse; also perf_counter
    ts2 = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts2.append(time.perf_counter() - t0)
    return np.mean(ts) * 1e3, np.median(ts2) * 1e3

X, _ = ef._points(x, P, w.spread)
Y = proc(X, 0.0, 36.0, u, mu, Re, wA, 0.0, f.cidx, f.sidx, deg)
x1, P1, _, _ = ef._moments(Y, w.wi, w.tail)
P1 = P1 + Q
X2, _ = ef._points(x1, P1, w.spread)
Z = ef.g_orb_batch(X2, 36.0, lmk, s_bi, 0.3, 75.8e-6, mu, wA, 0.0, 0.5)
parts = {
    "step": lambda: ef.orbit_ukf_step(x, P, Q, w.spread, w.wi, w.tail, 0.98, 0.0, 36.0, u, mu, Re, wA, 0.0,
                                      f.cidx, f.sidx, deg, z, lmk, s_bi, 0.3, 75.8e-6, 0.5, Rd, f.ukf.adapt, rk4),
    "points": lambda: ef._points(x, P, w.spread),
    "process": lambda: proc(X, 0.0, 36.0, u, mu, Re, wA, 0.0, f.cidx, f.sidx, deg),
    "moments": lambda: ef._moments(Y, w.wi, w.tail),
    "points2": lambda: ef._points(x1, P1, w.spread),
    "meas": lambda: ef.g_orb_batch(X2, 36.0, lmk, s_bi, 0.3, 75.8e-6, mu, wA, 0.0, 0.5),
    "update": lambda: ef._update(x1, P1, Q, X2, Z, z, np.diag(Rd), w.wi, w.tail, 0.98, f.ukf.adapt),
}
import os
print(ef.__file__, "load", os.getloadavg())
print(f"degree {deg} {'rk4' if rk4 else 'euler'} states {f.n}")
for k, fn in parts.items():
    a, b = med(fn)
    print(f"{k:10s} cpu-mean {a:.4f} ms  wall-median {b:.4f} ms")
