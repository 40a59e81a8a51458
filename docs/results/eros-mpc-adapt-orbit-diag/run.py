"""Targeted diagnostic (issue 13, focus 3): why ``FilterTuning(adapt_orbit="dynamics")`` gives
the MPC loop of issue 14 (``run eros --navigation ukf``) a larger dR than the default ``all``.

Runs the closed loop exactly as ``run_eros`` does (``build_loop``, one orbit-MPC period of
360 s at a time) with the chosen orbit-filter adaptation, and records after every orbit-filter
update (36 s): the truth radius error, the orbit filter's position error (RTN of the truth),
its radius error, the MEE block of its adapted process noise Q and covariance P, the
normalized innovations (pixel, range: nu / sqrt(R)), and the error of the filter's 4x4 field
in the acceleration at the truth position (RTN), against the true 4x4 and 15x15 fields.

    python docs/results/eros-mpc-adapt-orbit-diag/run.py OUT.npz --adapt-orbit all|dynamics
        [--days 2] [--seed 0] [--inclination 90]
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

import proxops.scenarios.eros.config as eros_config
from proxops.astro.gravity_sh import sh_acceleration
from proxops.astro.mee import rtn_dcm
from proxops.astro.smallbody import asteroid_dcm
from proxops.estimation.eros_filters import FilterTuning
from proxops.scenarios.eros.mission import build_loop
from proxops.scenarios.eros.mission_config import ErosRunConfig

ap = argparse.ArgumentParser()
ap.add_argument("out")
ap.add_argument("--adapt-orbit", default="all", choices=("all", "dynamics"))
ap.add_argument("--days", type=float, default=2.0)
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--inclination", type=float, default=90.0)
a = ap.parse_args()
tuning = FilterTuning(adapt_orbit=a.adapt_orbit)
cfg = ErosRunConfig(inclination_deg=a.inclination, days=a.days, navigation="ukf", seed=a.seed)
orig = eros_config.NavigationConfig
eros_config.NavigationConfig = lambda *ar, **kw: orig(*ar, **{"tuning": tuning, **kw})
try:
    loop, y = build_loop(cfg)
finally:
    eros_config.NavigationConfig = orig
nav = loop.nav
from proxops.astro.smallbody import ErosModel  # noqa: E402

field = ErosModel().gravity
mu, Re, wA, ph = nav.mu, nav.Re, nav.wA, nav.ph
tu = nav.cfg.tuning
rec = {k: [] for k in ("t", "dR", "pos", "rad_est_err", "q", "p", "nu_pix", "nu_rng",
                       "da4", "da15", "u", "coef")}
inner = nav.update


def update(t, y_truth, u_O, T_B, orbit):
    inner(t, y_truth, u_O, T_B, orbit)
    if not orbit:
        return
    o = nav.orb
    r = y_truth[0:3]
    R_IO = rtn_dcm(r, y_truth[3:6])
    rec["t"].append(t)
    rec["dR"].append(np.linalg.norm(r) - cfg.a_ref_km * 1e3)
    rec["pos"].append(nav.history_pos_err_rtn[-1])
    rec["rad_est_err"].append(np.linalg.norm(o.position()) - cfg.a_ref_km * 1e3)
    rec["q"].append(np.diag(o.ukf.Q)[:6].copy())
    rec["p"].append(np.diag(o.P)[:6].copy())
    nl = nav.n_landmarks[-1]
    nu = o.ukf.innovation
    sp = np.sqrt(tu.pixel_sigma ** 2 + tu.pixel_floor_variance)
    rec["nu_pix"].append(np.nan if nl == 0 else float(np.sqrt(np.mean((nu[:2 * nl] / sp) ** 2))))
    rec["nu_rng"].append(np.nan if nl == 0 else
                         float(np.sqrt(np.mean((nu[2 * nl:] / tu.range_sigma) ** 2))))
    R_IA = asteroid_dcm(t, wA, ph)
    rA = R_IA @ r
    Ce, Se = o.field()
    a_est = sh_acceleration(rA, mu, Re, Ce, Se, 2, Ce.shape[0] - 1)
    a4 = sh_acceleration(rA, mu, Re, field.C, field.S, 2, 4)
    a15 = sh_acceleration(rA, mu, Re, field.C, field.S, 2, 15)
    rec["da4"].append(R_IO @ (R_IA.T @ (a_est - a4)))
    rec["da15"].append(R_IO @ (R_IA.T @ (a_est - a15)))
    rec["u"].append(np.array(u_O, float))
    rec["coef"].append(np.array(o.x[6:]))


nav.update = update
c0 = time.process_time()
t = 0.0
for _ in range(int(np.ceil(cfg.days * 86400.0 / loop.om.mpc.dt))):
    y = loop.orbit_period(t, y)
    t += loop.om.mpc.dt
out = {k: np.array(v) for k, v in rec.items()}
out["truth_coef"] = nav.truth_coefficients
out["names"] = np.array(nav.coefficient_names)
np.savez_compressed(a.out, **out)
dR = np.abs(out["dR"])
pe = np.linalg.norm(out["pos"], axis=1)
print(json.dumps({"adapt_orbit": a.adapt_orbit, "seed": a.seed, "days": a.days,
                  "cpu_s": time.process_time() - c0, "dR_mean_m": float(dR.mean()),
                  "dR_max_m": float(dR.max()), "pos_err_mean_m": float(pe.mean()),
                  "radial_err_mean_m": float(np.abs(out["pos"][:, 0]).mean())}))
