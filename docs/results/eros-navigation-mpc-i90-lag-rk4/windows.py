"""2-day window means of the C20 / C22 / S22 errors ((estimate - NEAR15A) / |NEAR15A|, %) of
`proxops run eros` folders, from gravity.parquet.

Usage: python windows.py LABEL=DIR [LABEL=DIR ...]
"""
import sys

import numpy as np

from proxops.astro.gravity_sh import load_near15a
from proxops.sim.recorder import read_parquet

f = load_near15a()
COEF = (("C20", f.C[2, 0]), ("C22", f.C[2, 2]), ("S22", f.S[2, 2]))
for arg in sys.argv[1:]:
    label, d = arg.rsplit("=", 1)
    g = read_parquet(f"{d}/gravity.parquet")
    t = np.asarray(g["t_s"]) / 86400
    for k, true in COEF:
        e = 100 * (np.asarray(g[k]) - true) / abs(true)
        row = [f"d{d0}-{d0 + 2}: {e[(t > d0) & (t <= d0 + 2)].mean():+.2f}"
               for d0 in range(0, 14, 2)]
        print(f"{label:10s} {k} " + "  ".join(row))
