"""Focus 1 table: the S22 isolating runs, from their summary.json and timeseries.parquet.

Usage: python table.py LABEL=DIR [LABEL=DIR ...]
Per run: position / radial means, gyro bias (days 13-14), C20 / C22 / S22 at the end, the end
error over the orbit filter's own 1-sigma, and the days 13-14 mean of the error (estimate
minus NEAR15A over |truth|, the `est_` and `sd_` columns of the time series).
"""
import json
import sys

import numpy as np

from proxops.astro.gravity_sh import load_near15a
from proxops.sim.recorder import read_parquet

f = load_near15a()
COEF = (("C20", f.C[2, 0]), ("C22", f.C[2, 2]), ("S22", f.S[2, 2]))
print("| run | position 1-14 / 13-14 [m] | radial [m] | bias 13-14 [deg/h] | C20 / C22 / S22 "
      "end [%] | end / 1-sigma | S22 days 13-14 mean [%] | S22 1-sigma end [%] |")
print("|---|---|---|---|---|---|---|---|")
for arg in sys.argv[1:]:
    label, d = arg.rsplit("=", 1)
    s = json.load(open(f"{d}/summary.json"))
    ts = read_parquet(f"{d}/timeseries.parquet")
    t = np.asarray(ts["t"])
    tail = t > t[-1] - 2 * 86400
    end, sig, mean = [], [], {}
    for k, true in COEF:
        e = np.asarray(ts[f"est_{k}"]) - true
        sd = np.asarray(ts[f"sd_{k}"])
        end.append(f"{100 * e[-1] / abs(true):+.2f}")
        sig.append(f"{e[-1] / sd[-1]:+.1f}")
        mean[k] = (100 * e[tail].mean() / abs(true), 100 * sd[-1] / abs(true))
    print(f"| {label} | {s['position_error_mean_m']:.3f} / {s['position_error_mean_last2d_m']:.3f}"
          f" | {s['radial_error_mean_m']:.3f} | {s['gyro_bias_error_deg_h']:.4f} | "
          f"{' / '.join(end)} | {' / '.join(sig)} | {mean['S22'][0]:+.2f} | "
          f"{mean['S22'][1]:.2f} |")
