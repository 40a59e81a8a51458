"""Orbit-filter position error of a `proxops run eros --navigation ukf` folder, recomputed
from timeseries.parquet's `nav_pos_err_rtn` (independently of summary.json's
`_position_summary`): per-axis mean |e| / max |e| and the norm, days 1-N and the last 2 days,
and the daily means; the ΔR and the radius for context.

Usage: python rtn_table.py RESULTS_DIR
"""
import json
import sys

import numpy as np

from proxops.sim.recorder import read_parquet

d = sys.argv[1]
ts = read_parquet(f"{d}/timeseries.parquet")
t = np.asarray(ts["t"])
e = np.asarray(ts["nav_pos_err_rtn"])
print("samples", e.shape, "t", t[0], t[-1])
tail = t > t[-1] - 2 * 86400.0
rows = {"radial": np.abs(e[:, 0]), "tangential": np.abs(e[:, 1]), "normal": np.abs(e[:, 2]),
        "total": np.linalg.norm(e, axis=1)}
out = {}
for k, v in rows.items():
    out[k] = [float(v.mean()), float(v.max()), float(v[tail].mean()), float(v[tail].max())]
    print(f"{k:10s} all {v.mean():8.3f} / {v.max():8.3f}   "
          f"last2d {v[tail].mean():8.3f} / {v[tail].max():8.3f}")
day = np.minimum((t // 86400).astype(int), int(np.ceil(t[-1] / 86400)) - 1)
# (a sample at exactly t = 14 d belongs to day 14)
daily = [float(rows["total"][day == k].mean()) for k in range(day.max() + 1) if np.any(day == k)]
print("daily total", np.round(daily, 2).tolist())
dr = np.abs(np.asarray(ts["radius"]) - 34000.0)
print("dR mean/max (vs 34 km)", dr.mean(), dr.max())
s = json.load(open(f"{d}/summary.json"))
for k in ("position_error_mean_m", "position_error_max_m", "radial_error_mean_m",
          "position_error_mean_last2d_m", "radial_error_mean_last2d_m", "dR_mean_m", "dR_max_m",
          "fuel_kg", "torque_mean_mNm", "gyro_bias_error_deg_h", "cpu_s"):
    print(k, s.get(k))
print("gravity", {k: s["gravity"].get(k) for k in s["gravity"]} if s.get("gravity") else None)
json.dump({"rtn": out, "daily_total": daily}, open(f"{d}/rtn_table.json", "w"), indent=1)
