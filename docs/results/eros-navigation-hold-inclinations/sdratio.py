"""End error of C20, C22, S22 over the orbit filter's own 1-sigma, and the last-2-day spread."""
import sys

import numpy as np

from proxops.astro.gravity_sh import load_near15a
from proxops.sim.recorder import read_parquet

f = load_near15a()
for d in sys.argv[1:]:
    ts = read_parquet(f"{d}/timeseries.parquet")
    t = np.asarray(ts["t"])
    tail = t > t[-1] - 2 * 86400
    out = []
    for n, m, cs in ((2, 0, "C"), (2, 2, "C"), (2, 2, "S")):
        true = (f.C if cs == "C" else f.S)[n, m]
        e = np.asarray(ts[f"est_{cs}{n}{m}"]) - true
        sd = np.asarray(ts[f"sd_{cs}{n}{m}"])
        out.append(f"{cs}{n}{m}: end {100*e[-1]/abs(true):+.2f}% = {e[-1]/sd[-1]:+.1f} sd,"
                   f" days13-14 mean {100*e[tail].mean()/abs(true):+.2f}% range "
                   f"[{100*e[tail].min()/abs(true):+.2f},{100*e[tail].max()/abs(true):+.2f}]")
    print(d)
    print("  " + "\n  ".join(out))
