"""S22 error of the orbit filter over 14 days in the isolating runs (focus 1), with the
default's own +-1 sigma band.

Usage: python plot_s22.py OUT.png LABEL=DIR [LABEL=DIR ...] (first DIR: the default)
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from proxops.astro.gravity_sh import load_near15a
from proxops.sim.recorder import read_parquet

f = load_near15a()
true = f.S[2, 2]
fig, ax = plt.subplots(figsize=(9, 4.5))
for k, arg in enumerate(sys.argv[2:]):
    label, d = arg.rsplit("=", 1)
    ts = read_parquet(f"{d}/timeseries.parquet")
    t = np.asarray(ts["t"]) / 86400
    e = 100 * (np.asarray(ts["est_S22"]) - true) / abs(true)
    ax.plot(t, e, lw=0.9, label=label)
    if k == 0:
        sd = 100 * np.asarray(ts["sd_S22"]) / abs(true)
        ax.fill_between(t, -sd, sd, color="0.85", label=f"{label}: filter 1-sigma")
ax.axhline(0.5, color="k", lw=0.6, ls="--")
ax.axhline(-0.5, color="k", lw=0.6, ls="--", label="issue: ~0.5 %")
ax.set_xlim(1, 14)
ax.set_ylim(-15, 20)
ax.set_xlabel("time [days]")
ax.set_ylabel("S22 error (estimate - NEAR15A) / |S22| [%]")
ax.legend(fontsize=8, ncol=2)
ax.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(sys.argv[1], dpi=110)
