"""`proxops run eros-navigation` folders side by side: degree-2 errors and navigation figures.

Usage: python compare.py LABEL=DIR [LABEL=DIR ...]

Per run, recomputed from timeseries.parquet (the orbit filter's est_<coef> columns) and
summary.json: C20 / C22 / S22 signed error (estimate - NEAR15A) / |NEAR15A| [%] at the last
row, its mean over the 2-day windows 1-2, 2-4, ..., 12-14 and over days 13-14, the orbit
filter's 1-sigma at the end [%]; position / radial error mean (all rows and days 13-14); the
gyro-bias error (summary), the orbit / attitude UKF step medians (summary) and the
covariance repairs; the pixel / range innovation sd, all days and days 13-14 (summary), and
the user CPU of DIR/time.txt if there (the last line added in session 11: compare.txt was
printed before it).
"""
import json
import os
import sys

import numpy as np

from proxops.astro.gravity_sh import load_near15a
from proxops.sim.recorder import read_parquet

F = load_near15a()
TRUE = {"C20": F.C[2, 0], "C22": F.C[2, 2], "S22": F.S[2, 2]}
WINDOWS = ((1, 2), (2, 4), (4, 6), (6, 8), (8, 10), (10, 12), (12, 14))

for arg in sys.argv[1:]:
    label, d = arg.rsplit("=", 1)
    s = json.load(open(f"{d}/summary.json"))
    ts = read_parquet(f"{d}/timeseries.parquet")
    t = np.asarray(ts["t"]) / 86400
    end = t[-1]
    last2 = t > end - 2
    print(f"== {label} ({d}): {end:.2f} days, orbit-filter states "
          f"{6 + sum(1 for k in ts if k.startswith('est_') and not k.startswith('est_att'))}")
    for k, true in TRUE.items():
        e = 100 * (np.asarray(ts[f"est_{k}"]) - true) / abs(true)
        sd = 100 * np.asarray(ts[f"sd_{k}"])[-1] / abs(true)
        w = " ".join(f"{a}-{b}:{e[(t > a) & (t <= b)].mean():+.2f}" for a, b in WINDOWS
                     if ((t > a) & (t <= b)).any())
        print(f"  {k} end {e[-1]:+.2f} % (1-sigma {sd:.2f} %), last 2 d {e[last2].mean():+.2f} %;"
              f" windows {w}")
    pe = np.asarray(ts["pos_err_rtn"])
    pn = np.linalg.norm(pe, axis=1)
    print(f"  position mean {pn.mean():.3f} m (last 2 d {pn[last2].mean():.3f}), radial "
          f"{np.abs(pe[:, 0]).mean():.3f} m; gyro bias {s['gyro_bias_error_deg_h']:.4f} deg/h; "
          f"attitude max {s['attitude_error_max_deg']:.4f} deg")
    print(f"  orbit / attitude UKF step median {s['orbit_ukf_ms']['median']:.3f} / "
          f"{s['attitude_ukf_ms']['median']:.3f} ms; repairs {s['covariance_repairs']}; "
          f"wall {s['wall_s']:.0f} s")
    r = s["residuals"]
    cpu = ""
    if os.path.exists(f"{d}/time.txt"):
        cpu = [ln.split(":")[1].strip() for ln in open(f"{d}/time.txt") if "User time" in ln]
        cpu = f"; user CPU {cpu[0]} s" if cpu else ""
    print(f"  innovation sd pixel row / col / range {r['pixel_row'][1]:.3f} / "
          f"{r['pixel_col'][1]:.3f} px / {r['range'][1]:.2f} m (days 13-14 "
          f"{r['pixel_row'][3]:.3f} / {r['pixel_col'][3]:.3f} / {r['range'][3]:.2f}){cpu}")
