"""Figure bias_truth4_vs_15x15.png from the two runs' timeseries.parquet (run from the
worktree root after ``proxops run eros-navigation --inclination 90 --days 14 --out
results/nav-i90-t4sync`` and the same with ``--truth-degree 4 --out results/nav-i90-truth4``)."""

import matplotlib
import numpy as np
import pyarrow.parquet as pq

matplotlib.use("Agg")
import matplotlib.pyplot as plt

fig, ax = plt.subplots(figsize=(9, 4))
for p, lab in (("results/nav-i90-t4sync", "truth 15x15 (default run)"),
               ("results/nav-i90-truth4", "truth cut to degree 4")):
    tb = pq.read_table(p + "/timeseries.parquet")
    B = np.stack([tb.column(f"bias_err_{i}").to_numpy() for i in range(3)], 1)
    B *= 180 / np.pi * 3600
    t = tb.column("t").to_numpy()
    h = (t // 7200).astype(int)
    e = np.linalg.norm(B, axis=1)
    m = np.array([e[h == k].mean() for k in range(h.max() + 1)])
    ax.semilogy((np.arange(m.size) + 0.5) * 2 / 24, m, lw=1.0, label=lab)
ax.axhline(0.0025, color="k", ls="--", lw=0.8, label="thesis days 13-14 (0.0025)")
ax.set_xlabel("time [days]")
ax.set_ylabel("|gyro-bias error| [deg/h], 2-h means")
ax.set_ylim(3e-4, 3e-2)
ax.legend()
ax.grid(alpha=0.3)
ax.set_title("Attitude UKF gyro-bias error, i0 = 90 deg, seed 1: the unmodelled degrees 5-15")
fig.tight_layout()
fig.savefig("docs/results/eros-navigation-i90-truth4/bias_truth4_vs_15x15.png", dpi=110)
