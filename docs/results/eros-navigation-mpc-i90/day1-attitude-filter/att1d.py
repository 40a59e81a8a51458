"""The attitude filter's error over day 1: the MPC loop (`nav_att_err`) against navigation
only (`att_err`), per B axis (yaw x_B, pitch y_B, roll z_B), mean and max of |error| [deg].

Usage: python att1d.py MPC_RUN_DIR NAVIGATION_RUN_DIR
"""
import sys

import numpy as np

from proxops.sim.recorder import read_parquet

for name, d, col in (("MPC loop", sys.argv[1], "nav_att_err"),
                     ("navigation only", sys.argv[2], "att_err")):
    ts = read_parquet(f"{d}/timeseries.parquet")
    t = np.asarray(ts["t"])
    day1 = t <= 86400.0 + 1e-6
    a = np.degrees(np.abs(np.asarray(ts[col])))[day1]
    print(f"{name}: {len(a)} samples; mean yaw/pitch/roll {a.mean(axis=0).round(5).tolist()};"
          f" max {a.max(axis=0).round(5).tolist()}; max after 10 h "
          f"{a[t[day1] > 36000.0].max():.5f}")
