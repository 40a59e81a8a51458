"""Figure `pos_err_mpc_vs_nav.png`: 6-h means of the orbit filter's position error (norm and
|radial|) in the MPC loop (`proxops run eros --navigation ukf`, 14 d, i0 = 90 deg, seed 0)
beside the navigation-only default (`proxops run eros-navigation ... --seed 0`, orbit hold),
with the thesis's 14-day means (Table 6.9); prints the delta-v of both command histories and
the sample correlation of the two error norms.

Usage: python plot_pos.py MPC_DIR NAV_DIR OUT.png
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from proxops.sim.recorder import read_parquet

mpc = read_parquet(f"{sys.argv[1]}/timeseries.parquet")
nav = read_parquet(f"{sys.argv[2]}/timeseries.parquet")
em, en = np.asarray(mpc["nav_pos_err_rtn"]), np.asarray(nav["pos_err_rtn"])
tm, tn = np.asarray(mpc["t"]), np.asarray(nav["t"])


def bins(t, v, w=6 * 3600.0):
    k = (t // w).astype(int)
    k = np.minimum(k, int(np.ceil(t[-1] / w)) - 1)  # a sample at exactly 14 d joins the last bin
    idx = np.unique(k)
    return (idx + 0.5) * w / 86400.0, np.array([v[k == i].mean() for i in idx])


fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
for lab, t, e in (("MPC loop (run eros --navigation ukf)", tm, em),
                  ("navigation only, orbit hold (run eros-navigation)", tn, en)):
    x, y = bins(t, np.linalg.norm(e, axis=1))
    ax[0].plot(x, y, label=lab)
    x, y = bins(t, np.abs(e[:, 0]))
    ax[1].plot(x, y, label=lab)
ax[0].axhline(19.02, color="k", ls="--", lw=1, label="thesis mean days 1-14 (19.0 m)")
ax[0].axhline(13.94, color="gray", ls=":", lw=1, label="thesis mean days 13-14 (13.9 m)")
ax[1].axhline(1.746, color="k", ls="--", lw=1, label="thesis radial mean (1.75 m)")
ax[0].set_yscale("log")
ax[0].set_ylabel("|position error|, 6-h mean [m]")
ax[1].set_ylabel("|radial error|, 6-h mean [m]")
ax[1].set_xlabel("time [days]")
for a in ax:
    a.grid(alpha=0.3)
    a.legend(fontsize=7)
ax[0].set_title("Eros, i0 = 90 deg, 14 days, seed 0: orbit-filter position error")
fig.tight_layout()
fig.savefig(sys.argv[3], dpi=110)
dvm = np.linalg.norm(np.asarray(mpc["u_O"]), axis=1).sum() * 36.0
dvn = np.linalg.norm(np.asarray(nav["thrust"]), axis=1).sum() * 36.0
n = min(len(em), len(en))
c = np.corrcoef(np.linalg.norm(em[:n], axis=1), np.linalg.norm(en[:n], axis=1))[0, 1]
print(f"delta-v of the commands: MPC {dvm:.2f} m/s, navigation only {dvn:.2f} m/s")
print(f"corr(|e| MPC, |e| nav-only) sample by sample = {c:.3f}")
