"""Why the navigation-only scenario's gyro-bias error rises late in the run (issue 13).

What it shows: two measurements, both against the truth model:

1. The gravity-gradient torque that the attitude filter does not model (degrees 5-15 of
   NEAR15A; its torque model has the point mass, the estimated degree 2 and the orbit
   filter's degree 3-4) on the five-mass spacecraft held on the orbital frame, on circular
   polar orbits of radius ``r``, sampled every 120 s over one day of the rotating asteroid:
   rms |dT| and rms per body axis, against ``r``. The torque of degree n falls as
   ``r^-(n+3)``, so a lower orbit sees a larger unmodelled torque.
2. For each results folder of ``proxops run eros-navigation`` given: the daily mean orbit
   radius and the daily mean gyro-bias error norm (from ``timeseries.parquet``), and their
   correlation over days 3-14.

With ``orbit_control = "feedforward"`` (the navigation-only default until 2026-12-21) the
scenario flies the orbit with the feed-forward (6.29) on the estimated degree 2-4 field and no
feedback: the unmodelled field lets the radius drift (at i0 = 90 deg down to ~33.1 km mean on
day 14), while the MPC loop of issue 14 holds it within ~0.1 km of 34 km, and so does the
present default ``"hold"`` (within 0.04 km). docs/RESULTS.md (issue 13 section) has the
numbers.

    python examples/eros_bias_vs_radius.py [--radii 34,33,32] [--json FILE] [RESULTS_DIR ...]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from proxops.astro.mee import rtn_dcm
from proxops.astro.smallbody import ErosModel, PointMassSpacecraft, asteroid_dcm
from proxops.astro.smallbody.spacecraft import gravity_gradient_torque
from proxops.estimation.sensors import DEG_PER_H


def unmodelled_torque(r: float, modelled_degree: int = 4, step_s: float = 120.0,
                      days: float = 1.0) -> tuple[float, np.ndarray]:
    """rms |T_15 - T_d| [N m] and its rms per body axis, spacecraft on O, polar circle."""
    eros = ErosModel()
    g = eros.gravity
    sc = PointMassSpacecraft()
    C15, S15 = g.C.copy(), g.S.copy()
    Cd, Sd = np.zeros_like(C15), np.zeros_like(S15)
    k = modelled_degree + 1
    Cd[:k, :k], Sd[:k, :k] = C15[:k, :k], S15[:k, :k]
    n = np.sqrt(g.mu / r ** 3)
    T = []
    for t in np.arange(0.0, days * 86400.0, step_s):
        u = n * t
        r_I = r * np.array([np.cos(u), 0.0, np.sin(u)])
        v_I = r * n * np.array([-np.sin(u), 0.0, np.cos(u)])
        R_IB = rtn_dcm(r_I, v_I)  # B = O: x radial, y along-track, z orbit normal
        R_IA = asteroid_dcm(t, eros.omega, eros.phase)
        # (2.93) with the full field minus the modelled part
        T.append(gravity_gradient_torque(r_I, R_IB, R_IA, sc.offsets_B, sc.masses, g.mu,
                                         g.radius, C15, S15, 15)
                 - gravity_gradient_torque(r_I, R_IB, R_IA, sc.offsets_B, sc.masses, g.mu,
                                           g.radius, Cd, Sd, modelled_degree))
    T = np.array(T)
    return float(np.sqrt((T ** 2).sum(axis=1).mean())), np.sqrt((T ** 2).mean(axis=0))


def daily_radius_and_bias(folder: Path) -> dict[str, list[float] | float]:
    """Daily mean radius [km] and gyro-bias error norm [deg/h] of a results folder."""
    import pyarrow.parquet as pq

    tb = pq.read_table(folder / "timeseries.parquet")
    t = tb["t"].to_numpy() / 86400.0
    r = tb["radius"].to_numpy() / 1e3
    b = np.stack([tb[f"bias_err_{k}"].to_numpy() for k in range(3)], axis=1)
    nb = np.linalg.norm(b, axis=1) / DEG_PER_H
    nd = int(np.ceil(t[-1] - 1e-9))
    day = np.minimum(t.astype(int), nd - 1)
    rm = np.array([r[day == k].mean() for k in range(nd)])
    bm = np.array([nb[day == k].mean() for k in range(nd)])
    out: dict[str, list[float] | float] = {"radius_km": rm.round(3).tolist(),
                                           "bias_deg_h": bm.round(5).tolist()}
    if nd >= 5:
        out["corr_days_3_on"] = float(np.corrcoef(rm[2:], bm[2:])[0, 1])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radii", default="34,33.5,33,32.5,32", help="orbit radii [km]")
    ap.add_argument("--json", default=None, help="also write the numbers to this file")
    ap.add_argument("folders", nargs="*", help="results folders of run eros-navigation")
    a = ap.parse_args()
    res: dict[str, object] = {"torque": {}}
    for rk in (float(x) for x in a.radii.split(",")):
        rms, axes = unmodelled_torque(rk * 1e3)
        res["torque"][f"{rk:g}"] = {"rms_N_m": rms, "rms_axes_N_m": axes.tolist()}
        print(f"r = {rk:5.2f} km: unmodelled (deg 5-15) torque rms {rms:.3e} N m, per axis "
              f"{np.array2string(axes, precision=3)}")
    for f in a.folders:
        d = daily_radius_and_bias(Path(f))
        res[f] = d
        print(f"{f}:\n  daily radius [km] {d['radius_km']}\n  daily bias [deg/h] "
              f"{d['bias_deg_h']}\n  corr(radius, bias), days 3-: {d.get('corr_days_3_on')}")
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1, default=float))


if __name__ == "__main__":
    main()
