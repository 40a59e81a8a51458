"""S22 (and C22) error of the orbit filter against time: the default, the thrust lag
modelled, and the lag plus the RK4 process (session 8), with the default's own 1-sigma band.

Usage: python plot_s22.py OUT.png TITLE LABEL=DIR [LABEL=DIR ...] (first DIR: the default)
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from proxops.astro.gravity_sh import load_near15a
from proxops.sim.recorder import read_parquet

f = load_near15a()
fig, axes = plt.subplots(1, 2, figsize=(12, 4.3))
for ax, (name, true) in zip(axes, (("S22", f.S[2, 2]), ("C22", f.C[2, 2]))):
    for k, arg in enumerate(sys.argv[3:]):
        label, d = arg.rsplit("=", 1)
        ts = read_parquet(f"{d}/timeseries.parquet")
        t = np.asarray(ts["t"]) / 86400
        e = 100 * (np.asarray(ts[f"est_{name}"]) - true) / abs(true)
        ax.plot(t, e, lw=0.9, label=label)
        if k == 0:
            sd = 100 * np.asarray(ts[f"sd_{name}"]) / abs(true)
            ax.fill_between(t, -sd, sd, color="0.88", label=f"{label}: filter 1-sigma")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlim(1, 14)
    ax.set_ylim(-8, 20) if name == "S22" else ax.set_ylim(-3, 4)
    ax.set_xlabel("time [days]")
    ax.set_ylabel(f"{name} error (estimate - NEAR15A) / |{name}| [%]")
    ax.grid(alpha=0.3)
axes[0].legend(fontsize=7.5, loc="upper right", ncol=2, framealpha=0.9)
fig.suptitle(sys.argv[2], fontsize=10)
fig.tight_layout()
fig.savefig(sys.argv[1], dpi=110)
