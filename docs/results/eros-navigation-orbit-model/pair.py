import sys, numpy as np
from proxops.astro.gravity_sh import load_near15a
from proxops.sim.recorder import read_parquet
f = load_near15a(); T = {"C20": f.C[2,0], "C22": f.C[2,2], "S22": f.S[2,2]}
a, b = sys.argv[1], sys.argv[2]
A, B = read_parquet(f"{a}/timeseries.parquet"), read_parquet(f"{b}/timeseries.parquet")
ta, tb = np.asarray(A["t"]), np.asarray(B["t"])
n = min(len(ta), len(tb)); t = ta[:n] / 86400
for k in ("C22", "S22"):
    ea = 100 * (np.asarray(A[f"est_{k}"])[:n] - T[k]) / abs(T[k])
    eb = 100 * (np.asarray(B[f"est_{k}"])[:n] - T[k]) / abs(T[k])
    row = []
    for d0, d1 in ((1, 2), (2, 4), (4, 6), (6, 8), (8, 10), (10, 12), (12, 14)):
        m = (t > d0) & (t <= d1)
        if m.any():
            row.append(f"d{d0}-{d1}: {ea[m].mean():+.2f}/{eb[m].mean():+.2f}")
    print(k, " ".join(row))
