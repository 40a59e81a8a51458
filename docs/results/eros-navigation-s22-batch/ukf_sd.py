"""The orbit UKF's own 1-sigma of C20 / C22 / S22 [% of |NEAR15A|] at days 0.25, 1, 3, 6, 14
of each run, from timeseries.parquet (sd_ columns). Usage: python ukf_sd.py DIR [DIR ...]"""
import sys, numpy as np
from proxops.astro.gravity_sh import load_near15a
from proxops.sim.recorder import read_parquet
f = load_near15a(); T = {"C20": f.C[2,0], "C22": f.C[2,2], "S22": f.S[2,2]}
for d in sys.argv[1:]:
    A = read_parquet(f"{d}/timeseries.parquet"); t = np.asarray(A["t"]) / 86400
    out = []
    for day in (0.25, 1, 3, 6, 14):
        i = np.searchsorted(t, day) - 1
        if i < len(t) and t[-1] >= day - 1e-6:
            out.append(f"d{day:g}: " + "/".join(f"{100*np.asarray(A['sd_'+k])[i]/abs(T[k]):.3f}" for k in ("C20","C22","S22")))
    print(d, " | ".join(out))
