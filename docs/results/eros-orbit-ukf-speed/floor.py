"""Round-off floor of one compiled orbit-UKF step (theta = 1e-3) beside the fused-vs-reference
difference (session 12, issue 13).

For a degree-4 and a degree-6 filter at NEAR15A's coefficients with a correlated covariance
and 3 landmark measurements: the step with the fused RK4 process (``orbit_ukf_step``) against
the same algebra (``orbit_ukf_step.py_func``) with the reference ``f_orb_batch_rk4``; and, as
the floor, the reference step with its process outputs (MEE) moved by -1, 0 or +1 ulp at
random (3 draws). Units: x in posterior sigmas, P and Q in sqrt(P_ii P_jj), innovations in
px / m. Usage (worktree root): python docs/results/eros-orbit-ukf-speed/floor.py
"""
import numpy as np

import proxops.estimation.eros_filters as ef
from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.mrp import mrp_from_dcm
from proxops.astro.smallbody import ErosModel, asteroid_dcm

eros = ErosModel()
mu, Re, wA = eros.mu, eros.gravity.radius, eros.omega
G = eros.gravity
GLOB = ef.orbit_ukf_step.py_func.__globals__


def case(deg, rng):
    mee = np.array([34e3, 1e-3, -2e-3, 0.9, 0.1, 0.3])
    f = ef.OrbitFilter(mee, mu, Re, wA, 0.0, ef.FilterTuning(orbit_process="rk4"), n_max=deg)
    x = f.x.copy()
    nc = len(f.cidx)
    x[6:6 + nc] = [G.C[n, m] for n, m in f.cidx]
    x[6 + nc:] = [G.S[n, m] for n, m in f.sidx]
    A = rng.normal(size=(f.n, f.n)) * 0.1
    sd = np.sqrt(np.diag(f.P))
    P = (np.eye(f.n) + A @ A.T / f.n) * np.outer(sd, sd)
    r, v = rv_from_mee(mee, mu)
    s_bi = mrp_from_dcm(rtn_dcm(r, v))
    lmk = np.ascontiguousarray(asteroid_dcm(36.0, wA, 0.0) @ (0.4 * r)
                               + rng.normal(scale=400, size=(3, 3)))
    z = ef.g_orb_batch(x[None, :], 36.0, lmk, s_bi, 0.3, 75.8e-6, mu, wA, 0.0, 0.5)[0]
    z = z + rng.normal(scale=[0.5] * 6 + [5] * 3)
    w = f.ukf.weights
    Rd = np.concatenate([np.full(6, 0.25 + 1 / 12), np.full(3, 25.0)])
    u = np.array([1e-6, -2e-6, 3e-7])
    args = (x, P, f.ukf.Q.copy(), w.spread, w.wi, w.tail, 0.98, 0.0, 36.0, u, mu, Re, wA, 0.0,
            f.cidx, f.sidx, deg, z, lmk, s_bi, 0.3, 75.8e-6, 0.5, Rd, f.ukf.adapt, True)
    return args


def step_with(process, args):
    keep = GLOB["f_orb_batch_rk4_fused"]
    GLOB["f_orb_batch_rk4_fused"] = process
    try:
        return ef.orbit_ukf_step.py_func(*args)
    finally:
        GLOB["f_orb_batch_rk4_fused"] = keep


def report(a, b, name):
    s = np.sqrt(np.diag(b[1]))
    print(f"  {name}: x {(np.abs(a[0] - b[0]) / s).max():.2e} sigma, "
          f"P {(np.abs(a[1] - b[1]) / np.outer(s, s)).max():.2e}, "
          f"Q {(np.abs(a[2] - b[2]) / np.outer(s, s)).max():.2e}, "
          f"innovation {np.abs(a[3] - b[3]).max():.2e}")


for deg in (4, 6):
    rng = np.random.default_rng(5)
    args = case(deg, rng)
    ref = step_with(ef.f_orb_batch_rk4, args)
    print(f"degree {deg} ({args[0].shape[0]} states)")
    report(ef.orbit_ukf_step(*args), ref, "fused - reference          ")
    noise = np.random.default_rng(11)

    def nudged(*a):
        Y = ef.f_orb_batch_rk4(*a)
        Y[:, :6] += np.spacing(Y[:, :6]) * noise.choice([-1.0, 0.0, 1.0], size=Y[:, :6].shape)
        return Y

    for _ in range(3):
        report(step_with(nudged, args), ref, "reference, process +-1 ulp ")
