"""The orbit_actuator_lag check: each lag-modelled 14-day navigation run beside the default
(no-lag) run of the same seed and inclination, from their summary.json and timeseries.parquet.

Usage: python table.py LABEL=DIR [LABEL=DIR ...]
Per run: C20 / C22 / S22 at the end (estimate - NEAR15A over |NEAR15A|, %), the orbit
filter's own 1-sigma at the end (%), the end error in sigma, S22's days 13-14 mean (%), the
position and radial error means (days 1-14) and the gyro-bias error (days 13-14 mean).
"""
import json
import sys

import numpy as np

from proxops.astro.gravity_sh import load_near15a
from proxops.sim.recorder import read_parquet

f = load_near15a()
COEF = (("C20", f.C[2, 0]), ("C22", f.C[2, 2]), ("S22", f.S[2, 2]))
print("| run | C20 / C22 / S22 end [%] | 1-sigma end [%] | end / 1-sigma | S22 days 13-14 "
      "mean [%] | position / radial mean [m] | gyro bias 13-14 [deg/h] | days |")
print("|---|---|---|---|---|---|---|---|")
for arg in sys.argv[1:]:
    label, d = arg.rsplit("=", 1)
    s = json.load(open(f"{d}/summary.json"))
    ts = read_parquet(f"{d}/timeseries.parquet")
    t = np.asarray(ts["t"])
    tail = t > t[-1] - 2 * 86400
    end, sd_end, sig = [], [], []
    for k, true in COEF:
        e = np.asarray(ts[f"est_{k}"]) - true
        sd = np.asarray(ts[f"sd_{k}"])
        end.append(f"{100 * e[-1] / abs(true):+.2f}")
        sd_end.append(f"{100 * sd[-1] / abs(true):.2f}")
        sig.append(f"{e[-1] / sd[-1]:+.1f}")
        if k == "S22":
            s22_tail = 100 * e[tail].mean() / abs(true)
    print(f"| {label} | {' / '.join(end)} | {' / '.join(sd_end)} | {' / '.join(sig)} | "
          f"{s22_tail:+.2f} | {s['position_error_mean_m']:.3f} / {s['radial_error_mean_m']:.3f}"
          f" | {s['gyro_bias_error_deg_h']:.4f} | {t[-1] / 86400:.1f} |")
