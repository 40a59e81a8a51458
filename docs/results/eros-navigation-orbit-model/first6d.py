"""Figures over the first D days (default 6) of each run, from timeseries.parquet: position
and radial error means [m], gyro-bias error norm mean over the last 2 of the D days [deg/h],
C20 / C22 / S22 errors at day D [%] and S22 at day D in the filter's sigma.

Usage: python first6d.py [--days D] LABEL=DIR [LABEL=DIR ...]
"""
import sys

import numpy as np

from proxops.astro.gravity_sh import load_near15a
from proxops.estimation.sensors import DEG_PER_H
from proxops.sim.recorder import read_parquet

args = sys.argv[1:]
D = 6.0
if args and args[0] == "--days":
    D, args = float(args[1]), args[2:]
f = load_near15a()
T = {"C20": f.C[2, 0], "C22": f.C[2, 2], "S22": f.S[2, 2]}
print(f"| run | position / radial mean, days 0-{D:g} [m] | gyro bias days {D - 2:g}-{D:g} "
      f"[deg/h] | C20 / C22 / S22 at day {D:g} [%] | S22 / 1-sigma |")
print("|---|---|---|---|---|")
for a in args:
    label, d = a.rsplit("=", 1)
    ts = read_parquet(f"{d}/timeseries.parquet")
    t = np.asarray(ts["t"]) / 86400
    m = t <= D + 1e-9
    i = np.nonzero(m)[0][-1]
    p = np.asarray(ts["pos_err_rtn"])[m]
    b = np.linalg.norm(np.asarray(ts["bias_err"])[m & (t > D - 2)], axis=1) / DEG_PER_H
    e = {k: 100 * (np.asarray(ts[f"est_{k}"])[i] - v) / abs(v) for k, v in T.items()}
    s = (np.asarray(ts["est_S22"])[i] - T["S22"]) / np.asarray(ts["sd_S22"])[i]
    print(f"| {label} | {np.linalg.norm(p, axis=1).mean():.3f} / {np.abs(p[:, 0]).mean():.3f} | "
          f"{b.mean():.4f} | {e['C20']:+.2f} / {e['C22']:+.2f} / {e['S22']:+.2f} | {s:+.1f} |")
