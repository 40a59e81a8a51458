"""Median / max wall time (perf_counter, as proxops bench eros) of one compiled orbit-UKF step (27 states, 3 landmarks), euler vs rk4."""
import time
import numpy as np
from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.mrp import mrp_from_dcm
from proxops.astro.smallbody import ErosModel, asteroid_dcm
from proxops.estimation.eros_filters import FilterTuning, OrbitFilter, g_orb_batch
E = ErosModel(); mu, Re, wA = E.mu, E.gravity.radius, E.omega
mee = np.array([34e3, 1e-3, -2e-3, 1.0, 0.01, 0.3])
r, v = rv_from_mee(mee, mu)
lmk = asteroid_dcm(36.0, wA, 0.0) @ (0.45 * r) + np.array([[0, 0, 0], [500.0, 0, 0], [0, -700.0, 300.0]])
s = mrp_from_dcm(rtn_dcm(r, v)); u = np.array([1e-6, -2e-6, 0.0])
for proc in ("euler", "rk4"):
    f = OrbitFilter(mee, mu, Re, wA, 0.0, FilterTuning(orbit_process=proc))
    f.ukf.x[6:] = np.random.default_rng(0).normal(scale=0.02, size=21)
    z = g_orb_batch(f.x[None, :], 36.0, lmk, s, 0.3, 75.8e-6, mu, wA, 0.0, 0.5)[0]
    x0, P0, Q0 = f.ukf.x.copy(), f.ukf.P.copy(), f.ukf.Q.copy()
    ts = []
    for i in range(320):
        f.ukf.x, f.ukf.P, f.ukf.Q = x0.copy(), P0.copy(), Q0.copy()
        c = time.perf_counter(); f.step(0.0, 36.0, u, z, lmk, s); ts.append(time.perf_counter() - c)
    ts = np.array(ts[20:])
    print(f"{proc}: median {1e3*np.median(ts):.3f} ms, max {1e3*ts.max():.3f} ms (300 steps)")
