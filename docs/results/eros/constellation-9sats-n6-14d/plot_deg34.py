"""Fused degree-3-4 errors of two constellation runs over time (one panel per coefficient).

    python plot_deg34.py LABEL=RUN_FOLDER LABEL=RUN_FOLDER --out fig.png [--coefs C31,S31,C40]

Reads each run's ``gravity.parquet`` (the fused estimates every orbit-MPC period) and plots
(estimate - NEAR15A) / |NEAR15A| [%], with the +-20 % band of Tables 6.14-6.16.
"""
import argparse
from pathlib import Path

import matplotlib
import numpy as np
import pyarrow.parquet as pq

from proxops.astro.smallbody import ErosModel

matplotlib.use("Agg")
import matplotlib.pyplot as plt

ap = argparse.ArgumentParser()
ap.add_argument("runs", nargs="+")
ap.add_argument("--out", required=True)
ap.add_argument("--coefs", default="C31,S31,C40,C42,S42,C44")
a = ap.parse_args()
F = ErosModel().gravity
cs = a.coefs.split(",")
fig, axs = plt.subplots(len(cs), 1, figsize=(8, 2.0 * len(cs)), sharex=True)
for spec in a.runs:
    label, folder = spec.split("=", 1)
    tab = pq.read_table(Path(folder) / "gravity.parquet").to_pydict()
    t = np.asarray(tab["t_s"]) / 86400.0
    for ax, c in zip(axs, cs):
        true = (F.C if c[0] == "C" else F.S)[int(c[1]), int(c[2])]
        ax.plot(t, 100 * (np.asarray(tab[c]) - true) / abs(true), lw=0.9, label=label)
for ax, c in zip(axs, cs):
    ax.axhspan(-20, 20, color="0.92")
    ax.axhline(0, color="0.5", lw=0.5)
    ax.set_ylim(-60, 60)
    ax.set_ylabel(f"{c} error [%]")
axs[0].legend(fontsize=8)
axs[0].set_title("fused coefficient error, 9 satellites (band: +-20 %)")
axs[-1].set_xlabel("time [days]")
fig.tight_layout()
fig.savefig(a.out, dpi=100)
print(a.out)
