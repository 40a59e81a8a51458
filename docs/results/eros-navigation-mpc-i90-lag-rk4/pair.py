"""Two `proxops run eros --navigation ukf` folders side by side (e.g. the default and the
lag + RK4 run of the same seed), recomputed from timeseries.parquet / gravity.parquet and
summary.json, up to day D (so that an unfinished run compares at the same day).

Usage: python pair.py D LABEL=DIR [LABEL=DIR ...]
Per run: position / radial error mean (days 0-D and the last 2 days before D), the attitude
filter's error (norm of nav_att_err, mean / max, if recorded), the gyro-bias error daily
means (summary), C20 / C22 / S22 (estimate - NEAR15A) / |NEAR15A| at D and its mean over the
2 days before D, fuel (summary, whole run), dR = |r - 34 km| mean / max, MPC step medians /
max and CPU (summary).
"""
import json
import sys

import numpy as np

from proxops.astro.gravity_sh import load_near15a
from proxops.sim.recorder import read_parquet

f = load_near15a()
COEF = (("C20", f.C[2, 0]), ("C22", f.C[2, 2]), ("S22", f.S[2, 2]))
D = float(sys.argv[1])
for arg in sys.argv[2:]:
    label, d = arg.rsplit("=", 1)
    s = json.load(open(f"{d}/summary.json"))
    ts = read_parquet(f"{d}/timeseries.parquet")
    g = read_parquet(f"{d}/gravity.parquet")
    t = np.asarray(ts["t"])
    m = t <= D * 86400 + 1e-6
    tail = m & (t > (D - 2) * 86400)
    e = np.asarray(ts["nav_pos_err_rtn"])
    pos = np.linalg.norm(e, axis=1)
    print(f"== {label} ({d}), up to day {D} (run reaches {t[-1] / 86400:.2f} d)")
    print(f"position mean {pos[m].mean():.3f} m, last 2 d {pos[tail].mean():.3f} m; radial "
          f"{np.abs(e[m, 0]).mean():.3f} / {np.abs(e[tail, 0]).mean():.3f} m")
    if "nav_att_err" in ts:
        a = np.degrees(np.linalg.norm(np.asarray(ts["nav_att_err"]), axis=1))
        print(f"attitude-filter error mean {a[m].mean():.5f} max {a[m].max():.5f} deg; "
              f"last 2 d mean {a[tail].mean():.5f} max {a[tail].max():.5f} deg")
    else:
        print("attitude-filter error: not recorded in this run")
    gb = s["gyro_bias_error_daily_deg_h"]
    nd = int(round(D))
    print("gyro bias daily [deg/h]", np.round(gb[:nd], 4).tolist(),
          f"days {nd - 1}-{nd} mean {np.mean(gb[nd - 2:nd]):.4f}")
    tg = np.asarray(g["t_s"])
    mg = tg <= D * 86400 + 1e-6
    tg_tail = mg & (tg > (D - 2) * 86400)
    row = []
    for k, true in COEF:
        err = 100 * (np.asarray(g[k]) - true) / abs(true)
        row.append(f"{k} at D {err[mg][-1]:+.2f} %, last 2 d mean {err[tg_tail].mean():+.2f} %")
    print("; ".join(row))
    dr = np.abs(np.asarray(ts["radius"]) - 34000.0)
    print(f"dR mean / max {dr[m].mean():.2f} / {dr[m].max():.2f} m (days 0-D); summary (whole "
          f"run) fuel {s['fuel_kg']:.4f} kg, dR {s['dR_mean_m']:.2f} / {s['dR_max_m']:.2f} m")
    print(f"orbit MPC step median / max {1e3 * s['orbit_mpc_step_median_s']:.1f} / "
          f"{1e3 * s['orbit_mpc_step_max_s']:.0f} ms; attitude "
          f"{1e3 * s['attitude_mpc_step_median_s']:.1f} / "
          f"{1e3 * s['attitude_mpc_step_max_s']:.0f} ms; cpu {s['cpu_s']:.0f} s, wall "
          f"{s['wall_s']:.0f} s, load {s['load_average']}")
