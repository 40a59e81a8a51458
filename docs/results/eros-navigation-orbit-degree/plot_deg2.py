"""Signed error of the orbit filter's C20 / C22 / S22 [% of |NEAR15A|] against time for
`proxops run eros-navigation` folders (hourly means of the 36-s rows; dashed: +-1-sigma).

Usage: python plot_deg2.py OUT.png [title=TEXT] LABEL=DIR [LABEL=DIR ...]
(title: the figure's title after "Orbit filter degree-2 error, "; default the session-10 runs')
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from proxops.astro.gravity_sh import load_near15a  # noqa: E402
from proxops.sim.recorder import read_parquet  # noqa: E402

F = load_near15a()
TRUE = {"C20": F.C[2, 0], "C22": F.C[2, 2], "S22": F.S[2, 2]}
out = sys.argv[1]
runs = sys.argv[2:]
title = "i0 = 90 deg, seed 1, lag + RK4"
if runs and runs[0].startswith("title="):
    title = runs.pop(0).split("=", 1)[1]
fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
for arg in runs:
    label, d = arg.rsplit("=", 1)
    ts = read_parquet(f"{d}/timeseries.parquet")
    t = np.asarray(ts["t"]) / 86400
    h = (t * 24).astype(int)
    nb = h.max() + 1
    cnt = np.bincount(h, minlength=nb)
    ok = cnt > 0
    th = (np.bincount(h, t, nb)[ok] / cnt[ok])
    for ax, (k, true) in zip(axes, TRUE.items()):
        e = 100 * (np.asarray(ts[f"est_{k}"]) - true) / abs(true)
        sd = 100 * np.asarray(ts[f"sd_{k}"]) / abs(true)
        eh = np.bincount(h, e, nb)[ok] / cnt[ok]
        sh = np.bincount(h, sd, nb)[ok] / cnt[ok]
        (ln,) = ax.plot(th, eh, lw=1.2, label=label)
        ax.plot(th, sh, ls="--", lw=0.6, color=ln.get_color())
        ax.plot(th, -sh, ls="--", lw=0.6, color=ln.get_color())
for ax, k in zip(axes, TRUE):
    ax.axhline(0, color="k", lw=0.6)
    for y in (-0.5, 0.5):
        ax.axhline(y, color="r", lw=0.5, ls=":")
    ax.set_ylim(-8, 8)
    ax.set_ylabel(f"{k} error [%]")
    ax.grid(alpha=0.3)
axes[0].legend(loc="upper right", fontsize=8)
axes[0].set_title(f"Orbit filter degree-2 error, {title} (red dotted: +-0.5 %)")
axes[-1].set_xlabel("time [days]")
axes[-1].set_xlim(0, 14)
fig.tight_layout()
fig.savefig(out, dpi=110)
print("wrote", out)
