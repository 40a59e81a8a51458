"""Figure of the diagnostic: truth radius error, the estimate's radius error, the
navigation radial error and the 6-h mean radial error of the filter's field (both runs).

    python docs/results/eros-mpc-adapt-orbit-diag/plot.py ALL.npz DYNAMICS.npz OUT.png
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
for path, lab, c in ((sys.argv[1], "adapt_orbit = all", "C0"),
                     (sys.argv[2], "adapt_orbit = dynamics", "C3")):
    d = np.load(path)
    th = d["t"] / 3600.0
    axes[0].plot(th, d["dR"], c, lw=0.7, label=f"{lab}: truth |r| - a_ref")
    axes[0].plot(th, d["rad_est_err"], c, lw=0.5, ls=":", label=f"{lab}: estimate |r_hat| - a_ref")
    axes[1].plot(th, d["pos"][:, 0], c, lw=0.4, label=lab)
    w = 600  # 6 h of 36-s records
    lp = np.convolve(d["da15"][:, 0], np.ones(w) / w, mode="valid")
    axes[2].plot(th[w - 1:], lp * 1e6, c, lw=0.9, label=lab)
axes[0].set_ylabel("radius error [m]")
axes[0].legend(fontsize=7, ncol=2)
axes[1].set_ylabel("nav radial error [m]")
axes[1].legend(fontsize=7)
axes[2].axhline(0, color="k", lw=0.5)
axes[2].set_ylabel("6-h mean radial field\nerror [1e-6 m/s^2]")
axes[2].legend(fontsize=7)
axes[2].set_xlabel("time [h]")
axes[0].set_title("MPC loop (run eros --navigation ukf), i0 = 90 deg, seed 0")
fig.tight_layout()
fig.savefig(sys.argv[3], dpi=110)
