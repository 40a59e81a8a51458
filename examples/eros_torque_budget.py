"""The attitude torque budget at Eros (thesis Tables 6.6-6.7, notes ch. 6 Sec. 4.5).

What it shows: the torque that holding σ_B/O = 0 needs, the gravity-gradient torque (2.93) of
the five point masses of Table 6.1 in the 15x15 NEAR15A field, evaluated with the truth's own
routine along the circular 34 km reference orbits of the thesis (B = O, Keplerian phase), split
into the point-mass part (zero to rounding: the principal axes lie along O) and the
inhomogeneous part (the only part a learned gravity model can know in advance). Also printed:
the gravity-gradient stiffness 3 n^2 (J_zz - J_xx) about the in-track axis, and the angle at
which it would balance the mean inhomogeneous torque.

With ``--days D`` it also flies the perfect-navigation closed loop at i0 = 90 deg for D days
for the learning and Keplerian controllers at attitude-cost torque units 1 (SI), 0.1, 0.01
and 0.001 N m (notes P21; ``ErosRunConfig.torque_unit``) and prints T_U and the attitude
errors (about 20 s of CPU per run-day).

    python examples/eros_torque_budget.py [--days D]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from proxops.astro.mee import rtn_dcm, rv_from_mee
from proxops.astro.smallbody.eros import ErosModel
from proxops.astro.smallbody.spacecraft import gravity_gradient_torque
from proxops.scenarios.eros.gnc_models import TABLE_6_1_MASSES, point_mass_inertia

INCLINATIONS = (30.0, 60.0, 90.0, 120.0, 150.0)


def torque_along_reference(inclination_deg: float, a_m: float = 34e3, step_s: float = 60.0
                           ) -> dict[str, float]:
    """Mean |T| per axis and mean ||T|| [mN m] over one orbit, full field and point mass."""
    eros = ErosModel()
    f = eros.gravity
    C, S = np.ascontiguousarray(f.C), np.ascontiguousarray(f.S)
    off = np.ascontiguousarray(TABLE_6_1_MASSES[:, :3])
    m = np.ascontiguousarray(TABLE_6_1_MASSES[:, 3])
    n = np.sqrt(f.mu / a_m**3)
    x = np.array([a_m, 0.0, 0.0, np.tan(np.radians(inclination_deg) / 2), 0.0, 0.0])
    full, pm = [], []
    for t in np.arange(0.0, 2 * np.pi / n, step_s):
        x[5] = n * t
        r, v = rv_from_mee(x, f.mu)
        a = eros.omega * t + eros.phase
        R_IA = np.array([[np.cos(a), np.sin(a), 0.0], [-np.sin(a), np.cos(a), 0.0],
                         [0.0, 0.0, 1.0]])
        R_IB = rtn_dcm(r, v)  # σ_B/O = 0
        full.append(gravity_gradient_torque(r, R_IB, R_IA, off, m, f.mu, f.radius, C, S,
                                            f.C.shape[0] - 1))
        pm.append(gravity_gradient_torque(r, R_IB, R_IA, off, m, f.mu, f.radius, C, S, 0))
    full, pm = 1e3 * np.array(full), 1e3 * np.array(pm)
    return {"inclination_deg": inclination_deg,
            "mean_abs_xyz_mNm": np.abs(full).mean(axis=0).round(5).tolist(),
            "mean_norm_mNm": float(np.linalg.norm(full, axis=1).mean()),
            "max_norm_mNm": float(np.linalg.norm(full, axis=1).max()),
            "point_mass_max_mNm": float(np.abs(pm).max())}


def closed_loop(days: float, units=(1.0, 0.1, 0.01, 0.001)) -> list[dict]:
    """T_U and attitude errors of the perfect-navigation loop at i0 = 90 deg."""
    from proxops.scenarios.eros.mission import build_loop, summarize
    from proxops.scenarios.eros.mission_config import ErosRunConfig

    out = []
    for tu in units:
        for c in ("learning", "keplerian"):
            cfg = ErosRunConfig(inclination_deg=90.0, controller=c, days=days,
                                navigation="perfect", torque_unit=tu)
            loop, y = build_loop(cfg)
            t = 0.0
            while t < days * 86400.0 - 1.0:
                y = loop.orbit_period(t, y)
                t += loop.om.mpc.dt
            s = summarize(cfg, loop.log)
            eul = np.asarray(loop.log.euler)
            row = {"torque_unit_Nm": tu, "controller": c,
                   "torque_mean_mNm": round(s["torque_mean_mNm"], 4),
                   "attitude_error_mean_deg": np.round(s["attitude_error_mean_deg"], 3).tolist(),
                   "attitude_error_max_deg": np.round(s["attitude_error_max_deg"], 3).tolist(),
                   "signed_mean_deg": np.round(eul.mean(axis=0), 3).tolist()}
            print(json.dumps(row), flush=True)
            out.append(row)
    return out


def main(days: float = 0.0) -> dict:
    J = point_mass_inertia()
    f = ErosModel().gravity
    n = np.sqrt(f.mu / 34e3**3)
    k_pitch = 3 * n * n * (J[2, 2] - J[0, 0])  # N m / rad about y_O (in-track)
    rows = [torque_along_reference(i) for i in INCLINATIONS]
    for r in rows:
        print(json.dumps(r))
    ty = np.mean([r["mean_abs_xyz_mNm"][1] for r in rows]) * 1e-3
    print(f"stiffness about y_O: {k_pitch * 1e3:.3f} mN m/rad; balances the mean |T_y| "
          f"{ty * 1e3:.4f} mN m at {np.degrees(ty / k_pitch):.2f} deg")
    result = {"reference": rows, "stiffness_pitch_mNm_per_rad": k_pitch * 1e3}
    if days > 0:
        result["closed_loop"] = closed_loop(days)
    return result


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--days", type=float, default=0.0,
                   help="also fly the perfect-navigation loop this long (default: no)")
    main(p.parse_args().days)
